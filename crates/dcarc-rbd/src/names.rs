//! Names of the parameters (the columns of `Y`), displayed like `link2.mc_x`.
//!
//! Links and joints are numbered from 1 in names and messages (joint `i` moves link `i`;
//! link 0 is the fixed base), and from 0 in code indices.

use core::fmt;
use core::str::FromStr;

/// Names of the 10 parameters in the crate's order, as they appear in [`ParamName`]
/// (`link2.mc_x`, …).
pub const NAMES: [&str; 10] = [
    "m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz",
];

/// One of the 10 inertial parameters of a body, in the crate's (pinocchio's) order
/// `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` (R1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Inertial {
    /// Mass `m`.
    M,
    /// First moment `m c_x`.
    McX,
    /// First moment `m c_y`.
    McY,
    /// First moment `m c_z`.
    McZ,
    /// `I_xx` about the frame origin.
    Ixx,
    /// `I_xy` about the frame origin.
    Ixy,
    /// `I_yy` about the frame origin.
    Iyy,
    /// `I_xz` about the frame origin.
    Ixz,
    /// `I_yz` about the frame origin.
    Iyz,
    /// `I_zz` about the frame origin.
    Izz,
}

impl Inertial {
    /// All ten, in the crate's order.
    pub const ALL: [Inertial; 10] = [
        Inertial::M,
        Inertial::McX,
        Inertial::McY,
        Inertial::McZ,
        Inertial::Ixx,
        Inertial::Ixy,
        Inertial::Iyy,
        Inertial::Ixz,
        Inertial::Iyz,
        Inertial::Izz,
    ];

    /// Position `0..10` in the crate's order.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The parameter at position `k` of the crate's order (`None` for `k ≥ 10`).
    pub fn from_index(k: usize) -> Option<Self> {
        Self::ALL.get(k).copied()
    }

    /// The short name: `m`, `mc_x`, `mc_y`, `mc_z`, `I_xx`, `I_xy`, `I_yy`, `I_xz`, `I_yz`, `I_zz`.
    pub fn as_str(self) -> &'static str {
        NAMES[self.index()]
    }
}

/// What a column of `Y` (an entry of θ) is. Indices are 0-based; [`fmt::Display`] numbers
/// links and joints from 1: `link2.m`, `link2.mc_x`, `payload.I_zz`, `joint1.f_v`,
/// `joint1.f_c`, `joint1.I_a`, `joint1.cog_sin1`, `joint1.cog_cos3`. [`FromStr`] reads the
/// same spelling back.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamName {
    /// An inertial parameter of moving link `link` (the child of joint `link`).
    Link {
        /// 0-based link index.
        link: usize,
        /// Which of the 10.
        param: Inertial,
    },
    /// An inertial parameter of the payload, in the payload frame.
    Payload(Inertial),
    /// Viscous friction `f_v` of a joint: column `q̇_i`.
    Viscous {
        /// 0-based joint index.
        joint: usize,
    },
    /// Coulomb friction `f_c` of a joint: column `tanh(q̇_i / v_c,i)`.
    Coulomb {
        /// 0-based joint index.
        joint: usize,
    },
    /// Rotor (armature) inertia `I_a` of a joint: column `a_i`.
    RotorInertia {
        /// 0-based joint index.
        joint: usize,
    },
    /// Cogging amplitude of harmonic `k`: column `sin(2π k q_i / pitch)`.
    CoggingSin {
        /// 0-based joint index.
        joint: usize,
        /// Harmonic number `k ≥ 1`.
        harmonic: u16,
    },
    /// Cogging amplitude of harmonic `k`: column `cos(2π k q_i / pitch)`.
    CoggingCos {
        /// 0-based joint index.
        joint: usize,
        /// Harmonic number `k ≥ 1`.
        harmonic: u16,
    },
}

/// Which side of the mismatch split (spec, "Bounded parts of the mismatch go to the robust
/// term") a column belongs to by default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Split {
    /// The column's mismatch `Y_ij(x) − Y_ij(x_d)` is bounded by a small multiple of the
    /// tracking errors: it stays in `Ỹ_L` and enters the ζ of (R8).
    Lipschitz,
    /// The column is bounded, `|Y_ij| ≤ 1` for every state, so its mismatch is at most
    /// `2 |θ_j|`; it goes to `Ỹ_B` and into the robust term's `b_i`.
    Bounded,
}

impl ParamName {
    /// The joint (0-based) whose friction, rotor or cogging term this is; `None` for the
    /// inertial parameters.
    pub fn joint(&self) -> Option<usize> {
        match *self {
            ParamName::Viscous { joint }
            | ParamName::Coulomb { joint }
            | ParamName::RotorInertia { joint }
            | ParamName::CoggingSin { joint, .. }
            | ParamName::CoggingCos { joint, .. } => Some(joint),
            ParamName::Link { .. } | ParamName::Payload(_) => None,
        }
    }

    /// `sup |Y_ij|` over every state when it exists independently of the state: 1 for the
    /// Coulomb (`|tanh| ≤ 1`) and cogging (`|sin|, |cos| ≤ 1`) columns, `None` otherwise.
    pub fn entry_bound(&self) -> Option<f64> {
        match self {
            ParamName::Coulomb { .. }
            | ParamName::CoggingSin { .. }
            | ParamName::CoggingCos { .. } => Some(1.0),
            _ => None,
        }
    }

    /// The default split of the design: Coulomb columns are [`Split::Bounded`] (their
    /// Lipschitz constant `f_c / v_c` is huge for a sharp friction model); every other column,
    /// cogging included (Lipschitz constant `2π k / pitch`), is [`Split::Lipschitz`]. A design
    /// may move any column with an [`entry_bound`](Self::entry_bound) to the bounded side.
    pub fn default_split(&self) -> Split {
        match self {
            ParamName::Coulomb { .. } => Split::Bounded,
            _ => Split::Lipschitz,
        }
    }
}

impl fmt::Display for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParamName::Link { link, param } => write!(f, "link{}.{}", link + 1, param.as_str()),
            ParamName::Payload(param) => write!(f, "payload.{}", param.as_str()),
            ParamName::Viscous { joint } => write!(f, "joint{}.f_v", joint + 1),
            ParamName::Coulomb { joint } => write!(f, "joint{}.f_c", joint + 1),
            ParamName::RotorInertia { joint } => write!(f, "joint{}.I_a", joint + 1),
            ParamName::CoggingSin { joint, harmonic } => {
                write!(f, "joint{}.cog_sin{}", joint + 1, harmonic)
            }
            ParamName::CoggingCos { joint, harmonic } => {
                write!(f, "joint{}.cog_cos{}", joint + 1, harmonic)
            }
        }
    }
}

/// A string that is not a parameter name of the form [`ParamName`] displays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParseParamNameError;

impl fmt::Display for ParseParamNameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(
            "not a parameter name: expected linkK.{m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz}, \
             payload.<same>, or jointK.{f_v, f_c, I_a, cog_sinH, cog_cosH} with K, H ≥ 1",
        )
    }
}

fn one_based(s: &str) -> Option<usize> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let k: usize = s.parse().ok()?;
    k.checked_sub(1)
}

impl FromStr for ParamName {
    type Err = ParseParamNameError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (owner, what) = s.split_once('.').ok_or(ParseParamNameError)?;
        let inertial = || {
            Inertial::ALL
                .iter()
                .copied()
                .find(|p| p.as_str() == what)
                .ok_or(ParseParamNameError)
        };
        if owner == "payload" {
            return Ok(ParamName::Payload(inertial()?));
        }
        if let Some(k) = owner.strip_prefix("link") {
            let link = one_based(k).ok_or(ParseParamNameError)?;
            return Ok(ParamName::Link {
                link,
                param: inertial()?,
            });
        }
        let joint = owner
            .strip_prefix("joint")
            .and_then(one_based)
            .ok_or(ParseParamNameError)?;
        let harmonic = |rest: &str| -> Result<u16, ParseParamNameError> {
            let h: u16 = rest.parse().map_err(|_| ParseParamNameError)?;
            if h == 0 || !rest.bytes().all(|b| b.is_ascii_digit()) {
                return Err(ParseParamNameError);
            }
            Ok(h)
        };
        match what {
            "f_v" => Ok(ParamName::Viscous { joint }),
            "f_c" => Ok(ParamName::Coulomb { joint }),
            "I_a" => Ok(ParamName::RotorInertia { joint }),
            _ => {
                if let Some(rest) = what.strip_prefix("cog_sin") {
                    Ok(ParamName::CoggingSin {
                        joint,
                        harmonic: harmonic(rest)?,
                    })
                } else if let Some(rest) = what.strip_prefix("cog_cos") {
                    Ok(ParamName::CoggingCos {
                        joint,
                        harmonic: harmonic(rest)?,
                    })
                } else {
                    Err(ParseParamNameError)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn display_and_parse_round_trip() {
        let cases = [
            (
                ParamName::Link {
                    link: 1,
                    param: Inertial::McX,
                },
                "link2.mc_x",
            ),
            (
                ParamName::Link {
                    link: 0,
                    param: Inertial::M,
                },
                "link1.m",
            ),
            (ParamName::Payload(Inertial::Izz), "payload.I_zz"),
            (ParamName::Viscous { joint: 0 }, "joint1.f_v"),
            (ParamName::Coulomb { joint: 2 }, "joint3.f_c"),
            (ParamName::RotorInertia { joint: 5 }, "joint6.I_a"),
            (
                ParamName::CoggingSin {
                    joint: 0,
                    harmonic: 1,
                },
                "joint1.cog_sin1",
            ),
            (
                ParamName::CoggingCos {
                    joint: 0,
                    harmonic: 3,
                },
                "joint1.cog_cos3",
            ),
        ];
        for (name, text) in cases {
            assert_eq!(name.to_string(), text);
            assert_eq!(text.parse::<ParamName>(), Ok(name));
        }
        for bad in [
            "link0.m",
            "link2.mass",
            "joint.f_v",
            "joint1.cog_sin0",
            "joint1.cog_sin",
            "payload",
            "joint+1.f_v",
            "link1.m.x",
        ] {
            assert_eq!(bad.parse::<ParamName>(), Err(ParseParamNameError), "{bad}");
        }
    }
}
