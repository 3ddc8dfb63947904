//! Refusals of the URDF loader: each names the element, the value and the rule; the helpers
//! that spell elements and values in messages.

use std::fmt;

/// What kind of rule a URDF refusal is about (for matching; the message is in
/// [`UrdfError`]'s fields).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum UrdfErrorKind {
    /// The file could not be read.
    Io,
    /// The document is not well-formed URDF (the parser's message is the value).
    Parse,
    /// Two links or two joints share a name.
    DuplicateName,
    /// A joint names a parent or child link that does not exist.
    UnknownLink,
    /// A joint type other than revolute, continuous, prismatic or fixed.
    UnsupportedJoint,
    /// A `<mimic>` joint (its position is not a free coordinate).
    Mimic,
    /// A link is the child of two joints.
    SeveralParents,
    /// The joints form a closed loop.
    Loop,
    /// Several links have no parent joint.
    SeveralRoots,
    /// A tip, payload frame or locked joint named in the options does not exist.
    UnknownName,
    /// The moving joints do not form one chain from the root to the tip.
    Branch,
    /// More moving joints than the chain's capacity.
    TooManyJoints,
    /// No moving joint between the root and the tip.
    NoMovingJoint,
    /// A mass that is negative or not finite.
    BadMass,
    /// A number that is not finite where one is required.
    NotFinite,
    /// A joint axis that is zero.
    BadAxis,
    /// Joint limits that contradict each other or are negative.
    BadLimits,
    /// `<dynamics>` damping or friction that is negative.
    BadDynamics,
    /// An option value of `UrdfOptions` that is out of range.
    BadOption,
}

/// A refused URDF document or option: `element` names the URDF element (e.g. ``joint `elbow` ``),
/// `value` the offending value, `rule` the rule it breaks. Displays as
/// `element: value: rule`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UrdfError {
    /// The rule's kind.
    pub kind: UrdfErrorKind,
    /// The element, e.g. ``joint `elbow` `` or ``link `tool0` ``.
    pub element: String,
    /// The offending value, e.g. `type = "floating"`.
    pub value: String,
    /// The rule broken.
    pub rule: String,
}

impl UrdfError {
    pub(crate) fn new(
        kind: UrdfErrorKind,
        element: impl Into<String>,
        value: impl Into<String>,
        rule: impl Into<String>,
    ) -> Self {
        Self {
            kind,
            element: element.into(),
            value: value.into(),
            rule: rule.into(),
        }
    }
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.element, self.value, self.rule)
    }
}

impl std::error::Error for UrdfError {}

/// ``joint `name` ``.
pub(crate) fn joint(name: &str) -> String {
    format!("joint `{name}`")
}

/// ``link `name` ``.
pub(crate) fn link(name: &str) -> String {
    format!("link `{name}`")
}

/// Names as a value: `` `a`, `b` ``, at most 12 shown, then `… (k more)`.
pub(crate) fn list(names: &[&str]) -> String {
    const SHOWN: usize = 12;
    let mut s: Vec<String> = names.iter().take(SHOWN).map(|n| format!("`{n}`")).collect();
    if names.len() > SHOWN {
        s.push(format!("… ({} more)", names.len() - SHOWN));
    }
    s.join(", ")
}

/// Three numbers as a URDF attribute value: `"x y z"`.
pub(crate) fn triple(v: &[f64; 3]) -> String {
    format!("\"{} {} {}\"", v[0], v[1], v[2])
}
