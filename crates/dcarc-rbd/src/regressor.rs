//! The Slotine–Li regressor `Y(q, v, w, a)` of (R2) by the Niemeyer–Slotine recursion.
//!
//! # The recursion (body coordinates, Featherstone's spatial notation)
//!
//! With `ᶦX_p` the transform from link `i`'s parent to link `i` and `S_i` the joint's motion
//! subspace (see [`crate::chain`]), a forward pass computes, from `V_0 = W_0 = 0`,
//! `A_0 = −g` (gravity as a base acceleration, as RNEA does):
//!
//! ```text
//! V_i = ᶦX_p V_p + S_i v_i                      (velocity,  = J_i v)
//! W_i = ᶦX_p W_p + S_i w_i                      (            = J_i w)
//! A_i = ᶦX_p A_p + S_i a_i + W_i × (S_i v_i)    (            = J_i a + J̇_i(q, v) w)
//! ```
//!
//! and each link's body force
//!
//! ```text
//! f_i = I_i A_i + B_i(V_i) W_i,   B(V) = ½ [ (V×*) I + I (V×) + (I V)×̄ ],   (f×̄) U := U ×* f
//! ```
//!
//! so `f_i = I_i Z_i + ½ [V_i ×* (I_i W_i) + W_i ×* (I_i V_i)]` with `Z_i = A_i + ½ V_i × W_i`.
//! Joint torques are `τ_j = S_jᵀ Σ_{i ≥ j} ʲX_i* f_i`. Then
//! `Y(q, v, w, a) θ = M a + C w + G` with `M = Σ J_iᵀ I_i J_i` and
//! `C = Σ J_iᵀ (I_i J̇_i + B_i J_i)`: because `B_i` is skew-symmetric (`(V×*)ᵀ = −V×` and
//! `(f×̄)ᵀ = −f×̄`) and `Ṁ = Σ (J̇_iᵀ I_i J_i + J_iᵀ I_i J̇_i)` in body coordinates,
//! `Ṁ − 2C = Σ (J̇_iᵀ I_i J_i − J_iᵀ I_i J̇_i) − 2 Σ J_iᵀ B_i J_i` is skew-symmetric (P2).
//! At `w = v`, `B(V) V = V ×* I V` and the recursion is RNEA. (This is the world-frame
//! factorisation of Echeandia & Wensing, 2021, written in body coordinates; the tests check
//! P2 with central differences of `M`.)
//!
//! # Linear in the parameters
//!
//! `f_i = K_i π_i` with the 6×10 body regressor `K_i`; with `ω`, `v` the parts of a motion and
//! `e_k` the unit vectors, its columns are
//!
//! ```text
//! m:     (0,       b)          b = v_Z + ½ (ω_V × v_W + ω_W × v_V)
//! m c_k: (e_k × b, P e_k)      P = [ω_Z]× + ½ (ω_W ω_Vᵀ + ω_V ω_Wᵀ) − (ω_V · ω_W) 1
//! I_··:  (N ι, 0)              N ι = I ω_Z + ½ (ω_V × I ω_W + ω_W × I ω_V)
//! ```
//!
//! and `Y_{j, link i} = (ᶦX_j S_j)ᵀ K_i` for `j ≤ i` (zero for `j > i`). The axes `ᶦX_j S_j` are
//! carried forward with the links, so one forward pass fills `Y`: `O(n²)` with 10 dot products
//! per entry pair, no backward pass.

use crate::chain::Chain;
use crate::error::{check_len, RbdError};
use crate::spatial::Motion;
use dcarc::arm::ArmModel;
use dcarc::Real;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// The per-link pieces of `K_i` of the module docs: `b`, `P` and `N` (3×6 over
/// `ι = [I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`).
struct BodyRegressor<T: Real> {
    b: Vector3<T>,
    p: Matrix3<T>,
    n: SMatrix<T, 3, 6>,
}

/// `Ω(ω)` with `I ω = Ω(ω) ι`.
#[inline(always)]
fn omega<T: Real>(w: &Vector3<T>) -> SMatrix<T, 3, 6> {
    let z = T::zero();
    SMatrix::<T, 3, 6>::from_row_slice(&[
        w.x, w.y, z, w.z, z, z, z, w.x, w.y, z, w.z, z, z, z, z, w.x, w.y, w.z,
    ])
}

impl<T: Real> BodyRegressor<T> {
    #[inline(always)]
    fn new(v: &Motion<T>, w: &Motion<T>, a: &Motion<T>, same: bool) -> Self {
        let half: T = nalgebra::convert(0.5);
        if same {
            // w = v: Z = A, b = v_A + ω × v, P = [ω_A]× + [ω]×², N = Ω(ω_A) + [ω]× Ω(ω).
            let wx = v.w.cross_matrix();
            Self {
                b: a.v + v.w.cross(&v.v),
                p: a.w.cross_matrix() + wx * wx,
                n: omega(&a.w) + wx * omega(&v.w),
            }
        } else {
            let zw = a.w + v.w.cross(&w.w) * half;
            let zv = a.v + (v.w.cross(&w.v) + v.v.cross(&w.w)) * half;
            let b = zv + (v.w.cross(&w.v) + w.w.cross(&v.v)) * half;
            let sym = (w.w * v.w.transpose() + v.w * w.w.transpose()) * half;
            let p = zw.cross_matrix() + sym - Matrix3::identity() * v.w.dot(&w.w);
            let n = omega(&zw)
                + (v.w.cross_matrix() * omega(&w.w) + w.w.cross_matrix() * omega(&v.w)) * half;
            Self { b, p, n }
        }
    }

    /// Writes `sᵀ K` (10 entries) into row `row` of the column-major `y` whose columns
    /// `col0..col0+10` are `block` (`10 n` entries).
    #[inline(always)]
    fn write_row(&self, s: &Motion<T>, block: &mut [T], rows: usize, row: usize) {
        let h = self.b.cross(&s.w) + self.p.tr_mul(&s.v);
        let i = self.n.tr_mul(&s.w);
        let vals = [
            s.v.dot(&self.b),
            h.x,
            h.y,
            h.z,
            i[0],
            i[1],
            i[2],
            i[3],
            i[4],
            i[5],
        ];
        for (col, v) in block.chunks_exact_mut(rows).zip(vals) {
            col[row] = v;
        }
    }
}

impl<T: Real, const N: usize> Chain<T, N> {
    /// Writes `Y(q, v, w, a)` of (R2) into `y` (`n × p`, column-major, every entry
    /// overwritten), by the Niemeyer–Slotine recursion of the [module docs](crate::regressor):
    /// `Y(q, v, w, a) θ = M(q) a + C(q, v) w + G(q) + F(v) + cogging(q)`, with `C` satisfying
    /// (P2). Refuses slices of the wrong length; no allocation.
    pub fn try_regressor(
        &self,
        q: &[T],
        v: &[T],
        w: &[T],
        a: &[T],
        y: &mut [T],
    ) -> Result<(), RbdError> {
        let n = self.joints();
        check_len("q", n, q.len())?;
        check_len("v", n, v.len())?;
        check_len("w", n, w.len())?;
        check_len("a", n, a.len())?;
        check_len("y", n * self.num_params(), y.len())?;
        self.fill_regressor(q, v, w, a, y, false);
        Ok(())
    }

    /// The regressor with `same = true` when the caller knows `w == v` (cheaper body terms).
    pub(crate) fn fill_regressor(
        &self,
        q: &[T],
        v: &[T],
        w: &[T],
        a: &[T],
        y: &mut [T],
        same: bool,
    ) {
        let n = self.joints();
        for e in y.iter_mut() {
            *e = T::zero();
        }
        let same = same || v == w;
        let mut vp = Motion::zero();
        let mut wp = Motion::zero();
        let mut ap = Motion {
            w: Vector3::zeros(),
            v: -self.gravity_vector(),
        };
        let mut axes = [Motion::<T>::zero(); N];
        for i in 0..n {
            let joint = self.joint_data(i);
            let x = joint.xform(q[i]);
            let s = joint.subspace();
            let sv = s.scale(v[i]);
            let vi = x.motion_to_child(&vp).add(&sv);
            let wi = if same {
                vi
            } else {
                x.motion_to_child(&wp).add(&s.scale(w[i]))
            };
            let ai = x
                .motion_to_child(&ap)
                .add(&s.scale(a[i]))
                .add(&wi.cross(&sv));
            for axis in axes[..i].iter_mut() {
                *axis = x.motion_to_child(axis);
            }
            axes[i] = s;
            let body = BodyRegressor::new(&vi, &wi, &ai, same);
            let block = &mut y[n * 10 * i..n * 10 * (i + 1)];
            for (row, axis) in axes[..=i].iter().enumerate() {
                body.write_row(axis, block, n, row);
            }
            vp = vi;
            wp = wi;
            ap = ai;
        }
        self.fill_payload_columns(y);
        self.fill_joint_columns(q, v, a, y);
    }

    /// Payload columns: `Y_payload = Y_link · T(R, p)` (rows of joints after the link are 0).
    fn fill_payload_columns(&self, y: &mut [T]) {
        let Some(pl) = self.payload_data() else {
            return;
        };
        let n = self.joints();
        let (src, dst) = (10 * pl.link, 10 * n);
        for row in 0..=pl.link {
            let mut link_row = [T::zero(); 10];
            for (k, e) in link_row.iter_mut().enumerate() {
                *e = y[row + n * (src + k)];
            }
            for col in 0..10 {
                let mut acc = T::zero();
                for (k, e) in link_row.iter().enumerate() {
                    acc += *e * pl.map[(k, col)];
                }
                y[row + n * (dst + col)] = acc;
            }
        }
    }

    /// Friction, rotor-inertia and cogging columns (each on its joint's row only).
    fn fill_joint_columns(&self, q: &[T], v: &[T], a: &[T], y: &mut [T]) {
        let n = self.joints();
        for i in 0..n {
            let cols = self.cols(i);
            let terms = self.terms(i);
            if let Some(col) = cols.viscous {
                y[i + n * col] = v[i];
            }
            if let (Some(col), Some(v_c)) = (cols.coulomb, terms.coulomb) {
                y[i + n * col] = (v[i] / v_c).tanh();
            }
            if let Some(col) = cols.rotor {
                y[i + n * col] = a[i];
            }
            if let (Some(col), Some(cg)) = (cols.cogging, &terms.cogging) {
                let base = T::two_pi() * q[i] / cg.pitch();
                for (k, h) in cg.harmonics().iter().enumerate() {
                    let (s, co) = (base * nalgebra::convert::<f64, T>(f64::from(*h))).sin_cos();
                    y[i + n * (col + 2 * k)] = s;
                    y[i + n * (col + 2 * k + 1)] = co;
                }
            }
        }
    }
}

impl<T: Real, const N: usize> ArmModel<T> for Chain<T, N> {
    fn joints(&self) -> usize {
        Chain::joints(self)
    }

    fn num_params(&self) -> usize {
        Chain::num_params(self)
    }

    /// `Y(q, v, w, a)` by [`Chain::try_regressor`].
    ///
    /// # Panics
    /// If a slice has the wrong length (the trait has no error path; use
    /// [`Chain::try_regressor`] to get an [`RbdError`] instead).
    fn regressor(&self, q: &[T], v: &[T], w: &[T], a: &[T], y: &mut [T]) {
        if let Err(e) = self.try_regressor(q, v, w, a, y) {
            panic!("dcarc_rbd::Chain::regressor: {e}");
        }
    }
}
