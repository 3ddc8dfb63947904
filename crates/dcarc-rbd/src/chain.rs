//! The model of a serial chain: joints, optional per-joint terms, an optional payload, and
//! the layout of the parameter vector θ (R1).
//!
//! A [`Chain`] holds only the structure (geometry, which terms exist, gravity); every
//! quantity that can be identified or adapted — the inertial parameters of the links and the
//! payload, friction, rotor inertia, cogging amplitudes — lives in θ, passed to each call.
//!
//! | code | symbol | meaning |
//! |---|---|---|
//! | `rotation`, `translation` | `E_i`, `r_i` | joint `i`'s origin in its parent link's frame (URDF `<origin>`) |
//! | `axis` | `u_i` | unit joint axis in the joint (= child link) frame |
//! | `q[i]` | `q_i` | joint position (rad or m) |
//! | [`Chain::gravity_vector`] | `g` | gravity in the base frame (default `[0, 0, −9.81]`) |
//!
//! The child link's frame in the parent's is `(E_i Rot(u_i, q_i), r_i)` for a revolute joint
//! and `(E_i, r_i + E_i u_i q_i)` for a prismatic one.

pub use crate::cogging::{Cogging, MAX_HARMONICS};
use crate::error::{check_len, RbdError};
use crate::inertial;
use crate::names::{Inertial, ParamName};
use crate::spatial::{Motion, Xform};
use dcarc::scalar::{c, to_f64};
use dcarc::Real;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// The kind of a moving joint. A URDF `continuous` joint is [`JointKind::Revolute`] without
/// position limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis.
    Revolute,
    /// Translation by `q` (m) along the axis.
    Prismatic,
}

/// A joint as a user describes it: kind, origin in the parent link's frame, axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpec<T: Real> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// `E`: rotation parent link frame ← joint frame (URDF `<origin rpy>`).
    pub rotation: Matrix3<T>,
    /// `r`: the joint frame's origin in the parent link's frame (URDF `<origin xyz>`).
    pub translation: Vector3<T>,
    /// `u`: the joint axis in the joint frame (normalised by [`Chain::with_joint`]).
    pub axis: Vector3<T>,
}

impl<T: Real> JointSpec<T> {
    /// A revolute joint about `axis` with the identity origin.
    pub fn revolute(axis: Vector3<T>) -> Self {
        Self {
            kind: JointKind::Revolute,
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
            axis,
        }
    }

    /// A prismatic joint along `axis` with the identity origin.
    pub fn prismatic(axis: Vector3<T>) -> Self {
        Self {
            kind: JointKind::Prismatic,
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
            axis,
        }
    }

    /// The same joint with origin rotation `E` and translation `r`.
    pub fn with_origin(self, rotation: Matrix3<T>, translation: Vector3<T>) -> Self {
        Self {
            rotation,
            translation,
            ..self
        }
    }

    /// The same joint with a URDF origin: `E = rpy_matrix(rpy)`, `r = xyz`.
    pub fn with_origin_rpy(self, rpy: [T; 3], xyz: [T; 3]) -> Self {
        self.with_origin(rpy_matrix(rpy), Vector3::from(xyz))
    }
}

/// The rotation of URDF roll–pitch–yaw angles `[r, p, y]` (fixed axes x, y, z):
/// `R = Rz(y) Ry(p) Rx(r)`.
pub fn rpy_matrix<T: Real>(rpy: [T; 3]) -> Matrix3<T> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// A joint with the constant parts of its transform precomputed:
/// `E [u]×`, `E [u]×²` (so `E Rot(u, q) = E + sin q · E[u]× + (1 − cos q) · E[u]×²`) and `E u`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Joint<T: Real> {
    pub spec: JointSpec<T>,
    e1: Matrix3<T>,
    e2: Matrix3<T>,
    eu: Vector3<T>,
}

impl<T: Real> Joint<T> {
    fn new(spec: JointSpec<T>) -> Self {
        let ux = spec.axis.cross_matrix();
        let e1 = spec.rotation * ux;
        Self {
            spec,
            e1,
            e2: e1 * ux,
            eu: spec.rotation * spec.axis,
        }
    }

    /// The child link's placement in the parent link at position `q`.
    #[inline(always)]
    pub fn xform(&self, q: T) -> Xform<T> {
        match self.spec.kind {
            JointKind::Revolute => {
                let (s, co) = q.sin_cos();
                Xform {
                    r: self.spec.rotation + self.e1 * s + self.e2 * (T::one() - co),
                    p: self.spec.translation,
                }
            }
            JointKind::Prismatic => Xform {
                r: self.spec.rotation,
                p: self.spec.translation + self.eu * q,
            },
        }
    }

    /// The motion subspace `S` in the child frame: `(u, 0)` revolute, `(0, u)` prismatic.
    #[inline(always)]
    pub fn subspace(&self) -> Motion<T> {
        match self.spec.kind {
            JointKind::Revolute => Motion {
                w: self.spec.axis,
                v: Vector3::zeros(),
            },
            JointKind::Prismatic => Motion {
                w: Vector3::zeros(),
                v: self.spec.axis,
            },
        }
    }
}

/// The optional terms of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Terms<T: Real> {
    pub viscous: bool,
    /// `v_c` of the Coulomb column `tanh(q̇ / v_c)`.
    pub coulomb: Option<T>,
    pub rotor: bool,
    pub cogging: Option<Cogging<T>>,
}

impl<T: Real> Default for Terms<T> {
    fn default() -> Self {
        Self {
            viscous: false,
            coulomb: None,
            rotor: false,
            cogging: None,
        }
    }
}

/// A payload rigidly attached to a link: its frame's placement in the link frame and the
/// 10×10 map `T(R, p)` of [`inertial::transform_matrix`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Payload<T: Real> {
    pub link: usize,
    pub xform: Xform<T>,
    pub map: SMatrix<T, 10, 10>,
}

/// Column offsets of each joint's optional terms in θ.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct JointCols {
    pub viscous: Option<usize>,
    pub coulomb: Option<usize>,
    pub rotor: Option<usize>,
    pub cogging: Option<usize>,
}

/// A serial chain of up to `N` moving joints (R1), fixed-size storage, no allocation.
///
/// Built programmatically ([`Chain::new`], then the `with_*` methods, each returning the
/// extended chain or an error) or from a URDF (`urdf` feature, `urdf::Robot`).
///
/// # Parameter vector θ
///
/// [`Chain::param_names`] lists θ in this order (its names display like `link2.mc_x`):
/// 1. 10 per moving link `i = 1..n`, in link `i`'s frame about its origin,
///    `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` (pinocchio's
///    `toDynamicParameters`);
/// 2. the payload's 10, in the payload frame, if configured ([`Chain::with_payload`]);
/// 3. per joint `i = 1..n`, those enabled, in this order: viscous `f_v` (column `q̇_i`),
///    Coulomb `f_c` (column `tanh(q̇_i / v_c,i)`), rotor inertia `I_a` (column `q̈_i`);
/// 4. per joint `i = 1..n`, cogging: for each harmonic `k`, `sin(2π k q_i / pitch_i)` then
///    `cos(2π k q_i / pitch_i)`.
///
/// # Example: the one-joint linear motor
///
/// ```
/// use dcarc_rbd::{Chain, JointSpec};
/// use dcarc::arm::ArmModel;
/// use nalgebra::Vector3;
///
/// // M q̈ + B q̇ + F_c tanh(q̇/v_c) + a_1 sin(2π q/0.06) + … = u, horizontal (no gravity).
/// let motor = Chain::<f64, 1>::new()
///     .with_gravity(Vector3::zeros()).unwrap()
///     .with_joint(JointSpec::prismatic(Vector3::x())).unwrap()
///     .with_viscous(0).unwrap()
///     .with_coulomb(0, 1e-3).unwrap()
///     .with_cogging(0, 0.06, &[1, 3]).unwrap();
/// let names: Vec<String> = motor.param_names().map(|p| p.to_string()).collect();
/// assert_eq!(names[0], "link1.m");
/// assert_eq!(&names[10..], ["joint1.f_v", "joint1.f_c", "joint1.cog_sin1", "joint1.cog_cos1",
///                           "joint1.cog_sin3", "joint1.cog_cos3"]);
/// let mut y = vec![0.0; motor.num_params()];
/// motor.regressor(&[0.01], &[0.2], &[0.2], &[3.0], &mut y);
/// assert_eq!(y[0], 3.0); // the mass column is the acceleration
/// assert_eq!(y[10], 0.2); // viscous column q̇
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Chain<T: Real, const N: usize> {
    n: usize,
    joints: [Joint<T>; N],
    terms: [Terms<T>; N],
    gravity: Vector3<T>,
    payload: Option<Payload<T>>,
    cols: [JointCols; N],
    num_params: usize,
}

/// The std-side default: `f64`, at most 8 joints.
pub type DChain = Chain<f64, 8>;

impl<T: Real, const N: usize> Default for Chain<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

fn rotation_deviation<T: Real>(r: &Matrix3<T>) -> f64 {
    to_f64((r.transpose() * r - Matrix3::identity()).norm() + (r.determinant() - T::one()).abs())
}

fn arr<T: Real>(v: &Vector3<T>) -> [f64; 3] {
    [to_f64(v.x), to_f64(v.y), to_f64(v.z)]
}

impl<T: Real, const N: usize> Chain<T, N> {
    /// An empty chain (no joints) with gravity `[0, 0, −9.81]`.
    pub fn new() -> Self {
        let placeholder = Joint::new(JointSpec::revolute(Vector3::z()));
        Self {
            n: 0,
            joints: [placeholder; N],
            terms: [Terms::default(); N],
            gravity: Vector3::new(T::zero(), T::zero(), c(-9.81)),
            payload: None,
            cols: [JointCols::default(); N],
            num_params: 0,
        }
    }

    /// The chain with one more joint at its tip: the new joint's parent is the last link.
    /// The axis is normalised; the rotation must be a rotation matrix (to `√ε`).
    pub fn with_joint(mut self, spec: JointSpec<T>) -> Result<Self, RbdError> {
        let joint = self.n;
        if joint >= N {
            return Err(RbdError::TooManyJoints { capacity: N });
        }
        let norm = spec.axis.norm();
        if !norm.is_finite() || !(norm > T::zero()) {
            return Err(RbdError::BadAxis {
                joint,
                axis: arr(&spec.axis),
            });
        }
        if spec.rotation.iter().any(|v| !v.is_finite()) {
            return Err(RbdError::NotFinite {
                joint,
                what: "the origin rotation",
            });
        }
        if spec.translation.iter().any(|v| !v.is_finite()) {
            return Err(RbdError::NotFinite {
                joint,
                what: "the origin translation",
            });
        }
        let dev = rotation_deviation(&spec.rotation);
        if !(dev <= to_f64(T::default_epsilon().sqrt())) {
            return Err(RbdError::BadRotation {
                joint,
                deviation: dev,
            });
        }
        let spec = JointSpec {
            axis: spec.axis / norm,
            ..spec
        };
        self.joints[joint] = Joint::new(spec);
        self.terms[joint] = Terms::default();
        self.n += 1;
        self.relayout();
        Ok(self)
    }

    /// The chain with gravity `g` (base frame; the base accelerates at `−g` in the recursion).
    pub fn with_gravity(mut self, gravity: Vector3<T>) -> Result<Self, RbdError> {
        if gravity.iter().any(|v| !v.is_finite()) {
            return Err(RbdError::BadGravity {
                gravity: arr(&gravity),
            });
        }
        self.gravity = gravity;
        Ok(self)
    }

    fn check_joint(&self, joint: usize) -> Result<(), RbdError> {
        if joint < self.n {
            Ok(())
        } else {
            Err(RbdError::NoSuchJoint {
                joint,
                joints: self.n,
            })
        }
    }

    /// The chain with a viscous friction column `q̇_i` (parameter `joint<i>.f_v`) on `joint`.
    pub fn with_viscous(mut self, joint: usize) -> Result<Self, RbdError> {
        self.check_joint(joint)?;
        self.terms[joint].viscous = true;
        self.relayout();
        Ok(self)
    }

    /// The chain with a Coulomb friction column `tanh(q̇_i / v_c)` (parameter `joint<i>.f_c`)
    /// on `joint`; `v_c > 0` is the known velocity scale of the smooth sign.
    pub fn with_coulomb(mut self, joint: usize, v_c: T) -> Result<Self, RbdError> {
        self.check_joint(joint)?;
        if !v_c.is_finite() || !(v_c > T::zero()) {
            return Err(RbdError::BadCoulombVelocity {
                joint,
                v_c: to_f64(v_c),
            });
        }
        self.terms[joint].coulomb = Some(v_c);
        self.relayout();
        Ok(self)
    }

    /// The chain with a rotor-inertia column `q̈_i` (parameter `joint<i>.I_a`, the armature
    /// `I_a,i q̈_i` of R1) on `joint`; it adds `I_a,i` to `M_ii`.
    pub fn with_rotor_inertia(mut self, joint: usize) -> Result<Self, RbdError> {
        self.check_joint(joint)?;
        self.terms[joint].rotor = true;
        self.relayout();
        Ok(self)
    }

    /// The chain with cogging columns `sin(2π k q_i / pitch)`, `cos(2π k q_i / pitch)` for each
    /// harmonic `k` of `harmonics` on `joint` (parameters `joint<i>.cog_sin<k>`,
    /// `joint<i>.cog_cos<k>`). Replaces earlier cogging terms of that joint.
    pub fn with_cogging(
        mut self,
        joint: usize,
        pitch: T,
        harmonics: &[u16],
    ) -> Result<Self, RbdError> {
        self.check_joint(joint)?;
        if !pitch.is_finite() || !(pitch > T::zero()) {
            return Err(RbdError::BadPitch {
                joint,
                pitch: to_f64(pitch),
            });
        }
        let bad = harmonics.is_empty()
            || harmonics.len() > MAX_HARMONICS
            || harmonics.contains(&0)
            || harmonics
                .iter()
                .enumerate()
                .any(|(i, h)| harmonics[..i].contains(h));
        if bad {
            return Err(RbdError::BadHarmonics {
                joint,
                count: harmonics.len(),
            });
        }
        self.terms[joint].cogging = Some(Cogging::new(pitch, harmonics));
        self.relayout();
        Ok(self)
    }

    /// The chain with a payload of 10 parameters (`payload.m`, …) in a payload frame fixed to
    /// moving link `link` (0-based), placed by `rotation` (link ← payload) and `translation`
    /// (in the link frame). Its columns are link `link`'s columns times the 10×10 linear map
    /// of [`inertial::transform_matrix`]: `Y_payload = Y_link · T(R, p)`.
    pub fn with_payload(
        mut self,
        link: usize,
        rotation: Matrix3<T>,
        translation: Vector3<T>,
    ) -> Result<Self, RbdError> {
        self.check_joint(link)?;
        if rotation
            .iter()
            .chain(translation.iter())
            .any(|v| !v.is_finite())
        {
            return Err(RbdError::NotFinite {
                joint: link,
                what: "the payload placement",
            });
        }
        let dev = rotation_deviation(&rotation);
        if !(dev <= to_f64(T::default_epsilon().sqrt())) {
            return Err(RbdError::BadRotation {
                joint: link,
                deviation: dev,
            });
        }
        self.payload = Some(Payload {
            link,
            xform: Xform {
                r: rotation,
                p: translation,
            },
            map: inertial::transform_matrix(&rotation, &translation),
        });
        self.relayout();
        Ok(self)
    }

    fn relayout(&mut self) {
        let mut col = 10 * self.n + if self.payload.is_some() { 10 } else { 0 };
        for i in 0..self.n {
            let t = &self.terms[i];
            let mut take = |on: bool| {
                on.then(|| {
                    col += 1;
                    col - 1
                })
            };
            self.cols[i] = JointCols {
                viscous: take(t.viscous),
                coulomb: take(t.coulomb.is_some()),
                rotor: take(t.rotor),
                cogging: None,
            };
        }
        for i in 0..self.n {
            if let Some(cg) = &self.terms[i].cogging {
                self.cols[i].cogging = Some(col);
                col += 2 * cg.harmonics().len();
            }
        }
        self.num_params = col;
    }

    /// Number of moving joints `n`.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// Number of parameters `p` (length of θ, columns of `Y`).
    pub fn num_params(&self) -> usize {
        self.num_params
    }

    /// Gravity in the base frame.
    pub fn gravity_vector(&self) -> Vector3<T> {
        self.gravity
    }

    /// Joint `i` (0-based) as stored: the axis is unit length.
    pub fn joint(&self, i: usize) -> Option<&JointSpec<T>> {
        (i < self.n).then(|| &self.joints[i].spec)
    }

    /// The payload's link (0-based) and its frame's rotation (link ← payload) and origin, if
    /// a payload is configured.
    pub fn payload(&self) -> Option<(usize, Matrix3<T>, Vector3<T>)> {
        self.payload.map(|p| (p.link, p.xform.r, p.xform.p))
    }

    /// The Coulomb velocity scale `v_c` of `joint`, if it has a Coulomb column.
    pub fn coulomb_velocity(&self, joint: usize) -> Option<T> {
        (joint < self.n)
            .then(|| self.terms[joint].coulomb)
            .flatten()
    }

    /// The cogging terms of `joint`, if any.
    pub fn cogging(&self, joint: usize) -> Option<&Cogging<T>> {
        (joint < self.n)
            .then(|| self.terms[joint].cogging.as_ref())
            .flatten()
    }

    /// Forward kinematics: link `link`'s (0-based) frame in the base frame at `q`, as the
    /// rotation base ← link and the link origin in base coordinates,
    /// `(R, p)_link = (R, p)_1 ∘ … ∘ (R, p)_link` with each factor the joint's placement of its
    /// child in its parent.
    pub fn link_pose(&self, q: &[T], link: usize) -> Result<(Matrix3<T>, Vector3<T>), RbdError> {
        check_len("q", self.n, q.len())?;
        self.check_joint(link)?;
        let mut x = Xform::identity();
        for (joint, qi) in self.joints[..=link].iter().zip(q) {
            x = x.compose(&joint.xform(*qi));
        }
        Ok((x.r, x.p))
    }

    /// The name of parameter (column) `j`, `None` for `j ≥ p`.
    pub fn param_name(&self, j: usize) -> Option<ParamName> {
        let n = self.n;
        if j < 10 * n {
            return Some(ParamName::Link {
                link: j / 10,
                param: Inertial::from_index(j % 10)?,
            });
        }
        if self.payload.is_some() && j < 10 * n + 10 {
            return Some(ParamName::Payload(Inertial::from_index(j - 10 * n)?));
        }
        for (joint, c) in self.cols[..n].iter().enumerate() {
            if c.viscous == Some(j) {
                return Some(ParamName::Viscous { joint });
            }
            if c.coulomb == Some(j) {
                return Some(ParamName::Coulomb { joint });
            }
            if c.rotor == Some(j) {
                return Some(ParamName::RotorInertia { joint });
            }
            if let (Some(start), Some(cg)) = (c.cogging, &self.terms[joint].cogging) {
                if j >= start && j < start + 2 * cg.harmonics().len() {
                    let harmonic = cg.harmonics()[(j - start) / 2];
                    return Some(if (j - start).is_multiple_of(2) {
                        ParamName::CoggingSin { joint, harmonic }
                    } else {
                        ParamName::CoggingCos { joint, harmonic }
                    });
                }
            }
        }
        None
    }

    /// The names of θ's entries, in order (see the layout above); each displays like
    /// `link2.m`, `link2.mc_x`, `payload.m`, `joint1.f_v`, `joint1.cog_sin1`.
    pub fn param_names(&self) -> impl Iterator<Item = ParamName> + '_ {
        (0..self.num_params).filter_map(move |j| self.param_name(j))
    }

    /// The column of parameter `name`, `None` if the chain has no such parameter.
    pub fn param_index(&self, name: &ParamName) -> Option<usize> {
        (0..self.num_params).find(|&j| self.param_name(j).as_ref() == Some(name))
    }

    /// The same chain in another scalar type (through `f64`), e.g. `f64` → `f32` for firmware.
    pub fn cast<U: Real>(&self) -> Chain<U, N> {
        let cv = |v: &Vector3<T>| {
            Vector3::new(
                c::<U>(to_f64(v.x)),
                c::<U>(to_f64(v.y)),
                c::<U>(to_f64(v.z)),
            )
        };
        let cm = |m: &Matrix3<T>| m.map(|x| c::<U>(to_f64(x)));
        let mut out = Chain::<U, N>::new();
        out.gravity = cv(&self.gravity);
        out.n = self.n;
        for i in 0..self.n {
            let s = &self.joints[i].spec;
            out.joints[i] = Joint::new(JointSpec {
                kind: s.kind,
                rotation: cm(&s.rotation),
                translation: cv(&s.translation),
                axis: cv(&s.axis),
            });
            let t = &self.terms[i];
            out.terms[i] = Terms {
                viscous: t.viscous,
                coulomb: t.coulomb.map(|v| c::<U>(to_f64(v))),
                rotor: t.rotor,
                cogging: t.cogging.map(|cg| cg.cast()),
            };
        }
        out.payload = self.payload.map(|p| {
            let (r, t) = (cm(&p.xform.r), cv(&p.xform.p));
            Payload {
                link: p.link,
                xform: Xform { r, p: t },
                map: inertial::transform_matrix(&r, &t),
            }
        });
        out.relayout();
        out
    }

    pub(crate) fn joint_data(&self, i: usize) -> &Joint<T> {
        &self.joints[i]
    }

    pub(crate) fn terms(&self, i: usize) -> &Terms<T> {
        &self.terms[i]
    }

    pub(crate) fn cols(&self, i: usize) -> &JointCols {
        &self.cols[i]
    }

    pub(crate) fn payload_data(&self) -> Option<&Payload<T>> {
        self.payload.as_ref()
    }
}
