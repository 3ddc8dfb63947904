//! The 10 inertial parameters of a rigid body (R1) and their conversions.
//!
//! The crate's order is pinocchio's (`Inertia::toDynamicParameters`), in the body's frame and
//! about its origin:
//!
//! ```text
//! π = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]
//! ```
//!
//! with `c` the centre of mass and `I = I_c + m (|c|² 1 − c cᵀ)` the rotational inertia about
//! the frame origin (`I_c` about the centre of mass). Every map here is linear in `π`
//! except [`from_com`]/[`to_com`], which change between `(m, c, I_c)` and `π`.
//!
//! Other orders in the literature, with converters:
//! - Atkeson–An–Hollerbach (1986): `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz]`
//!   ([`to_aah`], [`from_aah`]);
//! - Khalil–Gautier (Khalil & Dombre): `[XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M]`, the same
//!   quantities about the link frame origin ([`to_khalil`], [`from_khalil`]).

pub use crate::names::NAMES;
use crate::spatial::{Inertia, Xform};
use dcarc::Real;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// The 10 inertial parameters in the crate's (pinocchio's) order,
/// `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`.
pub type Params<T> = [T; 10];

/// Parameters from mass `m`, centre of mass `c` and the rotational inertia `I_c` about the
/// centre of mass, all in the body frame: `π = [m, m c, I_c + m (|c|² 1 − c cᵀ)]` (parallel
/// axis theorem). `I_c` is symmetrised.
pub fn from_com<T: Real>(mass: T, com: &Vector3<T>, inertia_com: &Matrix3<T>) -> Params<T> {
    let half: T = nalgebra::convert(0.5);
    let ic = (inertia_com + inertia_com.transpose()) * half;
    let cx = com.cross_matrix();
    Inertia {
        m: mass,
        h: com * mass,
        i: ic - cx * cx * mass,
    }
    .to_params()
}

/// Mass, centre of mass and rotational inertia about the centre of mass of `π`:
/// `c = h / m`, `I_c = I − m (|c|² 1 − c cᵀ) = I + [h]×² / m`. `None` if `m` is not positive.
pub fn to_com<T: Real>(params: &Params<T>) -> Option<(T, Vector3<T>, Matrix3<T>)> {
    let b = Inertia::from_params(params);
    if !(b.m > T::zero()) {
        return None;
    }
    let hx = b.h.cross_matrix();
    Some((b.m, b.h / b.m, b.i + hx * hx / b.m))
}

/// The parameters of the same body expressed in another frame `A`, given the body frame's
/// rotation `rotation` (A ← body) and origin `translation` (in A):
///
/// ```text
/// m' = m,   h' = R h + m p,   I' = R I Rᵀ − [p]×[R h]× − [R h]×[p]× − m [p]×²
/// ```
pub fn transform<T: Real>(
    params: &Params<T>,
    rotation: &Matrix3<T>,
    translation: &Vector3<T>,
) -> Params<T> {
    Inertia::from_params(params)
        .to_parent(&Xform {
            r: *rotation,
            p: *translation,
        })
        .to_params()
}

/// The 10×10 matrix `T(R, p)` of [`transform`]: `transform(π, R, p) = T(R, p) π`. The map is
/// linear in `π`, so its columns are the images of the unit parameter vectors. A payload's
/// regressor columns are its link's columns times this matrix.
pub fn transform_matrix<T: Real>(
    rotation: &Matrix3<T>,
    translation: &Vector3<T>,
) -> SMatrix<T, 10, 10> {
    let mut t = SMatrix::<T, 10, 10>::zeros();
    for k in 0..10 {
        let mut e = [T::zero(); 10];
        e[k] = T::one();
        let col = transform(&e, rotation, translation);
        for (r, v) in col.iter().enumerate() {
            t[(r, k)] = *v;
        }
    }
    t
}

/// The sum of two bodies rigidly joined, both expressed in the same frame: `π_1 + π_2`.
pub fn add<T: Real>(a: &Params<T>, b: &Params<T>) -> Params<T> {
    core::array::from_fn(|k| a[k] + b[k])
}

/// From the crate's order to Atkeson–An–Hollerbach's
/// `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz]`.
pub fn to_aah<T: Real>(p: &Params<T>) -> Params<T> {
    [p[0], p[1], p[2], p[3], p[4], p[5], p[7], p[6], p[8], p[9]]
}

/// From Atkeson–An–Hollerbach's order to the crate's (inverse of [`to_aah`]).
pub fn from_aah<T: Real>(p: &Params<T>) -> Params<T> {
    [p[0], p[1], p[2], p[3], p[4], p[5], p[7], p[6], p[8], p[9]]
}

/// From the crate's order to Khalil–Gautier's `[XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M]`.
pub fn to_khalil<T: Real>(p: &Params<T>) -> Params<T> {
    [p[4], p[5], p[7], p[6], p[8], p[9], p[1], p[2], p[3], p[0]]
}

/// From Khalil–Gautier's order to the crate's (inverse of [`to_khalil`]).
pub fn from_khalil<T: Real>(k: &Params<T>) -> Params<T> {
    [k[9], k[6], k[7], k[8], k[0], k[1], k[3], k[2], k[4], k[5]]
}

/// A physical-consistency violation of one body's parameters (R1; issue 13 "Physical
/// consistency"): why the parameters cannot belong to a real rigid body.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Violation<T> {
    /// A parameter is NaN or infinite.
    NotFinite,
    /// The mass is not positive (`m > 0` required).
    NonPositiveMass {
        /// The mass `m`.
        mass: T,
    },
    /// The rotational inertia about the centre of mass is not positive definite
    /// (`I_c ≻ 0` required): its smallest principal moment.
    InertiaNotPositiveDefinite {
        /// The smallest eigenvalue of `I_c`.
        min_moment: T,
    },
    /// The principal moments `λ_1 ≤ λ_2 ≤ λ_3` of `I_c` break the triangle inequality
    /// `λ_1 + λ_2 ≥ λ_3`.
    TriangleInequality {
        /// The principal moments, ascending.
        moments: [T; 3],
    },
}

impl<T: Real + core::fmt::Display> core::fmt::Display for Violation<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Violation::NotFinite => write!(f, "a parameter is not finite"),
            Violation::NonPositiveMass { mass } => write!(f, "mass {mass} is not positive (m > 0 required)"),
            Violation::InertiaNotPositiveDefinite { min_moment } => write!(
                f,
                "the rotational inertia about the centre of mass is not positive definite (smallest principal moment {min_moment})"
            ),
            Violation::TriangleInequality { moments } => write!(
                f,
                "the principal moments {} ≤ {} ≤ {} break the triangle inequality λ1 + λ2 ≥ λ3",
                moments[0], moments[1], moments[2]
            ),
        }
    }
}

/// Checks that `π` belongs to a real rigid body: finite, `m > 0`, `I_c ≻ 0` and the triangle
/// inequality `λ_1 + λ_2 ≥ λ_3` of the principal moments of `I_c` (with a relative tolerance
/// of `√ε · tr I_c` for the last, so a flat lamina with `λ_1 + λ_2 = λ_3` passes). Returns the
/// first rule that fails.
pub fn check<T: Real>(params: &Params<T>) -> Result<(), Violation<T>> {
    if params.iter().any(|v| !v.is_finite()) {
        return Err(Violation::NotFinite);
    }
    let Some((_m, _c, ic)) = to_com(params) else {
        return Err(Violation::NonPositiveMass { mass: params[0] });
    };
    let ev = ic.symmetric_eigenvalues();
    let mut moments = [ev[0], ev[1], ev[2]];
    sort3(&mut moments);
    let scale = moments[2].abs();
    let tol = T::default_epsilon().sqrt() * scale;
    if !(moments[0] > T::zero()) {
        return Err(Violation::InertiaNotPositiveDefinite {
            min_moment: moments[0],
        });
    }
    if moments[0] + moments[1] < moments[2] - tol {
        return Err(Violation::TriangleInequality { moments });
    }
    Ok(())
}

fn sort3<T: Real>(a: &mut [T; 3]) {
    for i in 0..3 {
        for j in 0..2 - i {
            if a[j] > a[j + 1] {
                a.swap(j, j + 1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_round_trip_and_place_each_quantity() {
        let p = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
        assert_eq!(from_aah(&to_aah(&p)), p);
        assert_eq!(from_khalil(&to_khalil(&p)), p);
        // AAH: I_xz (crate index 7) comes right after I_xy.
        assert_eq!(
            to_aah(&p),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 7.0, 9.0, 10.0]
        );
        // Khalil: XX XY XZ YY YZ ZZ MX MY MZ M.
        assert_eq!(
            to_khalil(&p),
            [5.0, 6.0, 8.0, 7.0, 9.0, 10.0, 2.0, 3.0, 4.0, 1.0]
        );
    }

    #[test]
    fn parallel_axis_by_hand() {
        // A 2 kg point-like body with I_c = diag(0.1, 0.2, 0.3) at c = (0, 0, 0.5):
        // I_xx = 0.1 + 2·0.25 = 0.6, I_yy = 0.2 + 0.5 = 0.7, I_zz = 0.3, h = (0, 0, 1).
        let p = from_com::<f64>(
            2.0,
            &Vector3::new(0.0, 0.0, 0.5),
            &Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.3)),
        );
        let want = [2.0, 0.0, 0.0, 1.0, 0.6, 0.0, 0.7, 0.0, 0.0, 0.3];
        for (a, b) in p.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{p:?}");
        }
        let (m, c, ic) = to_com(&p).unwrap();
        assert_eq!(m, 2.0);
        assert!((c - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
        assert!((ic - Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.3))).norm() < 1e-15);
    }

    #[test]
    fn transform_matrix_matches_transform() {
        let r = crate::spatial::axis_rotation(&Vector3::new(1.0, 2.0, -0.5).normalize(), 0.9);
        let t = Vector3::new(0.3, -0.1, 0.2);
        let p = [2.0, 0.2, -0.1, 0.3, 0.5, 0.01, 0.4, -0.02, 0.03, 0.35];
        let direct = transform(&p, &r, &t);
        let via = transform_matrix(&r, &t) * SMatrix::<f64, 10, 1>::from_column_slice(&p);
        for k in 0..10 {
            assert!((direct[k] - via[k]).abs() < 1e-14);
        }
    }

    #[test]
    fn consistency_rules() {
        let ok = from_com(
            1.0,
            &Vector3::new(0.1, 0.0, 0.0),
            &Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.25)),
        );
        assert_eq!(check(&ok), Ok(()));
        let mut neg = ok;
        neg[0] = -1.0;
        assert_eq!(check(&neg), Err(Violation::NonPositiveMass { mass: -1.0 }));
        let point = from_com(1.0, &Vector3::new(0.1, 0.0, 0.0), &Matrix3::zeros());
        assert!(matches!(
            check(&point),
            Err(Violation::InertiaNotPositiveDefinite { .. })
        ));
        let tri = from_com::<f64>(
            1.0,
            &Vector3::zeros(),
            &Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, 0.5)),
        );
        assert!(
            matches!(check(&tri), Err(Violation::TriangleInequality { moments }) if (moments[2] - 0.5).abs() < 1e-12)
        );
        // A flat lamina sits on the boundary λ1 + λ2 = λ3 and passes.
        let lamina = from_com(
            1.0,
            &Vector3::zeros(),
            &Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.3)),
        );
        assert_eq!(check(&lamina), Ok(()));
        let mut nan = ok;
        nan[5] = f64::NAN;
        assert_eq!(check(&nan), Err(Violation::NotFinite));
    }
}
