//! The error every validation in a scenario reports.

use std::fmt;

/// A scenario field that breaks a rule: names the field path, the value found
/// and the rule it breaks, e.g. `plant.theta[1] = 7: must lie inside [theta_min, theta_max] = [0, 5]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted path of the field in the scenario file, e.g. `controller.epsilon`.
    pub path: String,
    /// The offending value, as written (or as parsed).
    pub value: String,
    /// The rule the value breaks, in words.
    pub rule: String,
    /// The line of the file that holds the field, with a caret under the
    /// field's value (set when the error is checked against the document's
    /// text, e.g. by `Scenario::from_toml_str`); shown after the error.
    pub snippet: Option<String>,
}

impl FieldError {
    /// Builds an error for field `path` holding `value` that breaks `rule`.
    pub fn new(path: impl Into<String>, value: impl fmt::Display, rule: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            value: value.to_string(),
            rule: rule.into(),
            snippet: None,
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.path, self.value, self.rule)
    }
}

impl std::error::Error for FieldError {}
