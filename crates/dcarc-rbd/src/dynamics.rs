//! Inverse dynamics, the joint-space inertia matrix, gravity, the Coriolis matrix realised by
//! the regressor, and forward dynamics — directly from θ, without forming `Y`.
//!
//! Every function here equals the corresponding product with the regressor (tested):
//!
//! | function | equals |
//! |---|---|
//! | [`Chain::model_torque`] | `Y(q, v, w, a) θ` |
//! | [`Chain::inverse_dynamics`] | `Y(q, v, v, a) θ = M a + C v + G + F(v)` (+ cogging) |
//! | [`Chain::gravity`] | `Y(q, 0, 0, 0) θ = G(q)` (+ cogging) |
//! | [`Chain::friction`] | `F(v)`: viscous and Coulomb columns times θ |
//! | [`Chain::coriolis_matrix`] | column `k`: `Y(q, v, e_k, 0) θ − Y(q, v, 0, 0) θ` |
//! | [`Chain::mass_matrix`] | column `k`: `Y(q, 0, 0, e_k) θ − G(q)`, by CRBA |
//!
//! Matrices are `n × n`, column-major (entry `(i, j)` at `i + n j`).

use crate::chain::Chain;
use crate::error::{check_len, RbdError};
use crate::inertial::{self, Violation};
use crate::linalg;
use crate::spatial::{Force, Inertia, Motion, Xform};
use dcarc::scalar::to_f64;
use dcarc::Real;
use nalgebra::Vector3;

/// Which of the state-dependent terms a pass of the recursion includes.
#[derive(Clone, Copy)]
struct Pass {
    gravity: bool,
    joint_terms: bool,
}

/// A body of the chain a consistency verdict is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Body {
    /// Moving link (0-based index; displayed from 1).
    Link(usize),
    /// The payload.
    Payload,
}

impl core::fmt::Display for Body {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Body::Link(i) => write!(f, "link {}", i + 1),
            Body::Payload => f.write_str("payload"),
        }
    }
}

/// The physical-consistency verdict of θ (R1; issue 13): per link and for the payload, the
/// first rule of [`inertial::check`] that fails. A body whose 10 parameters are all exactly
/// zero is an empty (massless) body and passes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Consistency<T: Real, const N: usize> {
    links: [Option<Violation<T>>; N],
    payload: Option<Violation<T>>,
    n: usize,
}

impl<T: Real, const N: usize> Consistency<T, N> {
    /// Whether every body passes.
    pub fn is_consistent(&self) -> bool {
        self.violations().next().is_none()
    }

    /// The violation of moving link `i` (0-based), if any.
    pub fn link(&self, i: usize) -> Option<Violation<T>> {
        self.links.get(i).copied().flatten()
    }

    /// The payload's violation, if any.
    pub fn payload(&self) -> Option<Violation<T>> {
        self.payload
    }

    /// Every failing body with its first failing rule, links first.
    pub fn violations(&self) -> impl Iterator<Item = (Body, Violation<T>)> + '_ {
        self.links[..self.n]
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.map(|v| (Body::Link(i), v)))
            .chain(self.payload.map(|v| (Body::Payload, v)))
    }
}

fn check_body<T: Real>(p: &[T]) -> Option<Violation<T>> {
    if p.iter().all(|v| *v == T::zero()) {
        return None;
    }
    let mut a = [T::zero(); 10];
    a.copy_from_slice(p);
    inertial::check(&a).err()
}

impl<T: Real, const N: usize> Chain<T, N> {
    fn check_theta(&self, theta: &[T]) -> Result<(), RbdError> {
        check_len("theta", self.num_params(), theta.len())
    }

    /// Link `i`'s spatial inertia from θ, with the payload merged into its link.
    #[inline(always)]
    fn link_inertia(&self, theta: &[T], i: usize) -> Inertia<T> {
        let body = Inertia::from_params(&theta[10 * i..10 * i + 10]);
        match self.payload_data() {
            Some(pl) if pl.link == i => {
                let n = self.joints();
                body.add(&Inertia::from_params(&theta[10 * n..10 * n + 10]).to_parent(&pl.xform))
            }
            _ => body,
        }
    }

    /// The Niemeyer–Slotine recursion of [`crate::regressor`] evaluated with θ: forward pass
    /// `V, W, A`, body forces `f_i = I_i Z_i + ½ [V_i ×* I_i W_i + W_i ×* I_i V_i]`, backward
    /// pass `τ_j = S_jᵀ F_j`, `F_p += ᵖX_j* F_j`; then the joint terms if asked.
    #[allow(clippy::too_many_arguments)] // the arguments of Y(q, v, w, a) θ, plus the pass
    fn recursion(
        &self,
        theta: &[T],
        q: &[T],
        v: &[T],
        w: Option<&[T]>,
        a: Option<&[T]>,
        pass: Pass,
        tau: &mut [T],
    ) {
        let n = self.joints();
        let half: T = nalgebra::convert(0.5);
        let mut xs = [Xform::<T>::identity(); N];
        let mut forces = [Force::<T>::zero(); N];
        let mut vp = Motion::zero();
        let mut wp = Motion::zero();
        let g = if pass.gravity {
            -self.gravity_vector()
        } else {
            Vector3::zeros()
        };
        let mut ap = Motion {
            w: Vector3::zeros(),
            v: g,
        };
        for i in 0..n {
            let joint = self.joint_data(i);
            let x = joint.xform(q[i]);
            let s = joint.subspace();
            let sv = s.scale(v[i]);
            let vi = x.motion_to_child(&vp).add(&sv);
            let wi = match w {
                Some(w) => x.motion_to_child(&wp).add(&s.scale(w[i])),
                None => vi,
            };
            let mut ai = x.motion_to_child(&ap).add(&wi.cross(&sv));
            if let Some(a) = a {
                ai = ai.add(&s.scale(a[i]));
            }
            let inertia = self.link_inertia(theta, i);
            forces[i] = match w {
                None => inertia.apply(&ai).add(&vi.cross_force(&inertia.apply(&vi))),
                Some(_) => {
                    let z = ai.add(&vi.cross(&wi).scale(half));
                    let sym = vi
                        .cross_force(&inertia.apply(&wi))
                        .add(&wi.cross_force(&inertia.apply(&vi)));
                    inertia.apply(&z).add(&sym.scale(half))
                }
            };
            xs[i] = x;
            vp = vi;
            wp = wi;
            ap = ai;
        }
        for i in (0..n).rev() {
            tau[i] = self.joint_data(i).subspace().dot(&forces[i]);
            if i > 0 {
                let up = xs[i].force_to_parent(&forces[i]);
                forces[i - 1] = forces[i - 1].add(&up);
            }
        }
        if pass.joint_terms {
            self.add_joint_terms(theta, q, v, a, tau);
        }
    }

    /// `τ_i += f_v q̇_i + f_c tanh(q̇_i / v_c) + I_a a_i + Σ_k (s_k sin + c_k cos)(2π k q_i / pitch)`.
    fn add_joint_terms(&self, theta: &[T], q: &[T], v: &[T], a: Option<&[T]>, tau: &mut [T]) {
        for (i, t) in tau.iter_mut().enumerate().take(self.joints()) {
            let cols = self.cols(i);
            let terms = self.terms(i);
            if let Some(col) = cols.viscous {
                *t += theta[col] * v[i];
            }
            if let (Some(col), Some(v_c)) = (cols.coulomb, terms.coulomb) {
                *t += theta[col] * (v[i] / v_c).tanh();
            }
            if let (Some(col), Some(a)) = (cols.rotor, a) {
                *t += theta[col] * a[i];
            }
            if let (Some(col), Some(cg)) = (cols.cogging, &terms.cogging) {
                let base = T::two_pi() * q[i] / cg.pitch();
                for (k, h) in cg.harmonics().iter().enumerate() {
                    let (s, co) = (base * nalgebra::convert::<f64, T>(f64::from(*h))).sin_cos();
                    *t += theta[col + 2 * k] * s + theta[col + 2 * k + 1] * co;
                }
            }
        }
    }

    /// `τ = Y(q, v, w, a) θ = M(q) a + C(q, v) w + G(q) + F(v) + cogging(q)` (R2), by the
    /// Niemeyer–Slotine recursion with θ (`O(n)`), without forming `Y`.
    pub fn model_torque(
        &self,
        theta: &[T],
        q: &[T],
        v: &[T],
        w: &[T],
        a: &[T],
        tau: &mut [T],
    ) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        for (name, s) in [("q", q), ("v", v), ("w", w), ("a", a)] {
            check_len(name, n, s.len())?;
        }
        check_len("tau", n, tau.len())?;
        let pass = Pass {
            gravity: true,
            joint_terms: true,
        };
        self.recursion(
            theta,
            q,
            v,
            if v == w { None } else { Some(w) },
            Some(a),
            pass,
            tau,
        );
        Ok(())
    }

    /// Inverse dynamics `τ = M(q) a + C(q, v) v + G(q) + F(v) + cogging(q) = Y(q, v, v, a) θ`
    /// (R1, R5) by RNEA: body forces `f_i = I_i A_i + V_i ×* I_i V_i`. Includes the rotor
    /// inertia `I_a a` (pinocchio's armature) and friction, which pinocchio's `rnea` omits.
    pub fn inverse_dynamics(
        &self,
        theta: &[T],
        q: &[T],
        v: &[T],
        a: &[T],
        tau: &mut [T],
    ) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        for (name, s) in [("q", q), ("v", v), ("a", a)] {
            check_len(name, n, s.len())?;
        }
        check_len("tau", n, tau.len())?;
        self.recursion(
            theta,
            q,
            v,
            None,
            Some(a),
            Pass {
                gravity: true,
                joint_terms: true,
            },
            tau,
        );
        Ok(())
    }

    /// The position-only torque `Y(q, 0, 0, 0) θ`: generalised gravity `G(q)` plus the
    /// cogging terms (zero for a chain without cogging, where this is pinocchio's
    /// `computeGeneralizedGravity`).
    pub fn gravity(&self, theta: &[T], q: &[T], g: &mut [T]) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        check_len("q", n, q.len())?;
        check_len("g", n, g.len())?;
        let zeros = [T::zero(); N];
        self.recursion(
            theta,
            q,
            &zeros[..n],
            None,
            None,
            Pass {
                gravity: true,
                joint_terms: true,
            },
            g,
        );
        Ok(())
    }

    /// Friction `F(v)`: `f_v,i q̇_i + f_c,i tanh(q̇_i / v_c,i)` per joint (zero where a joint has
    /// no friction column), so that `Y(q, v, w, 0) θ − gravity − F(v) = C(q, v) w`.
    pub fn friction(&self, theta: &[T], v: &[T], f: &mut [T]) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        check_len("v", n, v.len())?;
        check_len("f", n, f.len())?;
        for (i, out) in f.iter_mut().enumerate() {
            let cols = self.cols(i);
            *out = T::zero();
            if let Some(col) = cols.viscous {
                *out += theta[col] * v[i];
            }
            if let (Some(col), Some(v_c)) = (cols.coulomb, self.terms(i).coulomb) {
                *out += theta[col] * (v[i] / v_c).tanh();
            }
        }
        Ok(())
    }

    /// The Coriolis matrix realised by the regressor, `C(q, v) w = Y(q, v, w, 0) θ −
    /// Y(q, v, 0, 0) θ`, column `k` from the recursion with `w = e_k`, `a = 0` and no gravity
    /// or joint terms (`n` passes, `O(n²)`). It satisfies (P2), `xᵀ(Ṁ − 2C)x = 0`, and
    /// `C(q, v) v` is the Coriolis/centrifugal vector; it need not equal the Christoffel `C`.
    /// `c` is `n × n` column-major.
    pub fn coriolis_matrix(
        &self,
        theta: &[T],
        q: &[T],
        v: &[T],
        c: &mut [T],
    ) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        check_len("q", n, q.len())?;
        check_len("v", n, v.len())?;
        check_len("c", n * n, c.len())?;
        let mut e = [T::zero(); N];
        for k in 0..n {
            e[k] = T::one();
            let pass = Pass {
                gravity: false,
                joint_terms: false,
            };
            self.recursion(
                theta,
                q,
                v,
                Some(&e[..n]),
                None,
                pass,
                &mut c[n * k..n * k + n],
            );
            e[k] = T::zero();
        }
        Ok(())
    }

    /// The joint-space inertia matrix `M(q)` (P1) by the composite rigid body algorithm:
    /// `I^c_i = I_i + Σ_children ⁱX_c* I^c_c ᶜX_i`, `M_ji = S_jᵀ ʲX_i* I^c_i S_i` (`j ≤ i`,
    /// symmetric), plus the rotor inertia `I_a,i` on the diagonal. `m` is `n × n`
    /// column-major, both triangles written.
    pub fn mass_matrix(&self, theta: &[T], q: &[T], m: &mut [T]) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        check_len("q", n, q.len())?;
        check_len("m", n * n, m.len())?;
        self.crba(theta, q, |i, j, v| m[i + n * j] = v);
        Ok(())
    }

    /// CRBA, handing each entry `(row, col, value)` of `M(q)` (both triangles) to `put`.
    fn crba(&self, theta: &[T], q: &[T], mut put: impl FnMut(usize, usize, T)) {
        let n = self.joints();
        let mut xs = [Xform::<T>::identity(); N];
        let mut comp = [Inertia::<T>::zero(); N];
        for i in 0..n {
            xs[i] = self.joint_data(i).xform(q[i]);
            comp[i] = self.link_inertia(theta, i);
        }
        for i in (0..n).rev() {
            let s = self.joint_data(i).subspace();
            let mut f = comp[i].apply(&s);
            let rotor = self.cols(i).rotor.map_or(T::zero(), |col| theta[col]);
            put(i, i, s.dot(&f) + rotor);
            for j in (0..i).rev() {
                f = xs[j + 1].force_to_parent(&f);
                let mji = self.joint_data(j).subspace().dot(&f);
                put(j, i, mji);
                put(i, j, mji);
            }
            if i > 0 {
                let up = comp[i].to_parent(&xs[i]);
                comp[i - 1] = comp[i - 1].add(&up);
            }
        }
    }

    /// Forward dynamics: `q̈ = M(q)⁻¹ (τ − Y(q, v, v, 0) θ)` by nalgebra's Cholesky
    /// factorisation of the CRBA matrix on the stack ([`linalg::cholesky_solve`]). Refuses an
    /// `M(q)` that is not positive definite, naming the joint whose pivot failed.
    pub fn forward_dynamics(
        &self,
        theta: &[T],
        q: &[T],
        v: &[T],
        tau: &[T],
        ddq: &mut [T],
    ) -> Result<(), RbdError> {
        let n = self.joints();
        self.check_theta(theta)?;
        for (name, s) in [("q", q), ("v", v), ("tau", tau)] {
            check_len(name, n, s.len())?;
        }
        check_len("ddq", n, ddq.len())?;
        // bias h = C v + G + F + cogging
        let mut h = [T::zero(); N];
        self.recursion(
            theta,
            q,
            v,
            None,
            None,
            Pass {
                gravity: true,
                joint_terms: true,
            },
            &mut h[..n],
        );
        // M(q) column-major n × n in the first n² entries.
        let mut mm = [[T::zero(); N]; N];
        let mm = mm.as_flattened_mut();
        self.crba(theta, q, |i, j, v| mm[i + n * j] = v);
        // M q̈ = τ − h
        let mut x = [T::zero(); N];
        for i in 0..n {
            x[i] = tau[i] - h[i];
        }
        linalg::cholesky_solve::<T, N>(&mm[..n * n], &mut x[..n], n).map_err(|p| {
            RbdError::NotPositiveDefinite {
                joint: p.index,
                pivot: to_f64(p.value),
            }
        })?;
        ddq.copy_from_slice(&x[..n]);
        Ok(())
    }

    /// The physical-consistency verdict of θ per body (R1): mass > 0, rotational inertia
    /// about the centre of mass positive definite, triangle inequality of its principal
    /// moments ([`inertial::check`]); all-zero bodies pass as empty. A NaN or wrong-length θ
    /// gives [`RbdError::DimensionMismatch`] or a `NotFinite` verdict.
    pub fn physical_consistency(&self, theta: &[T]) -> Result<Consistency<T, N>, RbdError> {
        self.check_theta(theta)?;
        let n = self.joints();
        let mut links = [None; N];
        for (i, l) in links.iter_mut().enumerate().take(n) {
            *l = check_body(&theta[10 * i..10 * i + 10]);
        }
        let payload = self
            .payload_data()
            .and_then(|_| check_body(&theta[10 * n..10 * n + 10]));
        Ok(Consistency { links, payload, n })
    }
}
