//! Rule helpers shared by every validation in the crate — scenarios,
//! references, disturbances, integrator options — so that one rule is
//! worded one way: each error names the key path, the value and the rule.

use crate::error::FieldError;

/// `v` finite.
pub fn finite(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(path, v, "must be a finite number"))
    }
}

/// `v` finite and > 0.
pub fn positive(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(path, v, "must be finite and > 0"))
    }
}

/// `v` finite and ≥ 0.
pub fn non_negative(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(path, v, "must be finite and >= 0"))
    }
}

/// Every entry satisfies `rule`; errors name `path[i]`.
pub fn each(
    path: &str,
    v: &[f64],
    rule: fn(&str, f64) -> Result<(), FieldError>,
) -> Result<(), FieldError> {
    for (i, &x) in v.iter().enumerate() {
        rule(&format!("{path}[{i}]"), x)?;
    }
    Ok(())
}

/// Length check.
pub fn len(path: &str, v: &[f64], expected: usize, what: &str) -> Result<(), FieldError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(FieldError::new(
            path,
            format!("{:?} (length {})", v, v.len()),
            format!("must have {expected} entries ({what})"),
        ))
    }
}

/// The key path of `field` inside the table at `path`: `{path}.{field}`.
pub fn at(path: &str, field: &str) -> String {
    format!("{path}.{field}")
}

/// A law of some plant kind, as the law-keys rules name it.
pub trait NamedLaw: Copy + PartialEq + 'static {
    /// The name a scenario file gives the law (`law = "..."`).
    fn name(self) -> &'static str;
}

/// Which laws read a `[controller]` key.
#[derive(Debug, Clone, Copy)]
pub enum Readers<L: 'static> {
    /// Every law but these.
    AllBut(&'static [L]),
    /// These laws only.
    Only(&'static [L]),
}

/// One `[controller]` key that not every law reads: which laws read it and
/// which require it.
#[derive(Debug, Clone, Copy)]
pub struct LawKey<L: 'static> {
    /// The key, as the file spells it.
    pub key: &'static str,
    /// The laws that read it.
    pub readers: Readers<L>,
    /// The laws that require it (a subset of its readers).
    pub required_by: &'static [L],
}

/// A plant kind's table of law-specific `[controller]` keys: the one place
/// the rules "a law reads this key" and "a law requires this key" live. A key
/// given to a law that does not read it is refused, naming the key and the
/// law; a key a law requires is refused when missing; studies drop a base's
/// keys a compared law does not read ([`LawKeys::reads`]). Keys not in the
/// table are read by every law.
#[derive(Debug, Clone, Copy)]
pub struct LawKeys<L: 'static>(pub &'static [LawKey<L>]);

fn quoted<L: NamedLaw>(laws: &[L]) -> String {
    laws.iter()
        .map(|l| format!("{:?}", l.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

impl<L: NamedLaw> LawKeys<L> {
    /// `true` if `law` reads `key` (every key outside the table).
    pub fn reads(&self, law: L, key: &str) -> bool {
        self.0
            .iter()
            .find(|k| k.key == key)
            .is_none_or(|k| match k.readers {
                Readers::AllBut(laws) => !laws.contains(&law),
                Readers::Only(laws) => laws.contains(&law),
            })
    }

    /// Refuses the first key (in the table's order) `given` to a law that does
    /// not read it.
    pub fn refuse_unread(&self, law: L, given: impl Fn(&str) -> bool) -> Result<(), FieldError> {
        for k in self.0 {
            if !given(k.key) || self.reads(law, k.key) {
                continue;
            }
            let rule = match k.readers {
                Readers::AllBut(_) => {
                    format!("not used by law = {:?}: remove it", law.name())
                }
                Readers::Only(laws) => format!(
                    "not used by law = {:?} (only by {}): remove it",
                    law.name(),
                    quoted(laws)
                ),
            };
            return Err(FieldError::new(
                format!("controller.{}", k.key),
                "(given)",
                rule,
            ));
        }
        Ok(())
    }

    /// Refuses the first key (in the table's order) that `law` requires and
    /// is not `given`.
    pub fn require(&self, law: L, given: impl Fn(&str) -> bool) -> Result<(), FieldError> {
        for k in self.0 {
            if k.required_by.contains(&law) && !given(k.key) {
                return Err(FieldError::new(
                    format!("controller.{}", k.key),
                    "(missing)",
                    format!("required for law = {:?}", law.name()),
                ));
            }
        }
        Ok(())
    }
}
