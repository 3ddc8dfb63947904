//! The continuous extension of a Dormand–Prince step (Hairer, Nørsett & Wanner, §II.6; the
//! dense output of Hairer's `dopri5.f`): a polynomial of degree 4 in `θ = (t − t_n)/h` built
//! from the stages the step computed anyway.

// Dense output of Dormand & Prince (Hairer, Nørsett & Wanner, §II.6; CONTD5 of
// Hairer's dopri5.f): the coefficients d_j of the θ⁴ term of the quartic
// continuous extension. They are the last column of the matrix P of scipy's
// RK45 (`_dense_output`), whose other columns the form below builds from
// x_old, x_new, k1 and k7.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The continuous extension of the last accepted step, and the state it was last evaluated
/// at.
#[derive(Debug, Clone)]
pub(super) struct DenseOutput {
    /// Coefficients `r_1 … r_4` of the continuous extension of the last
    /// accepted step (`r_0` is the state at the start of the step).
    r: [Vec<f64>; 4],
    /// The interpolated state handed to the output callback.
    x: Vec<f64>,
}

impl DenseOutput {
    /// The work space for states of dimension `dim`.
    pub(super) fn new(dim: usize) -> Self {
        Self {
            r: std::array::from_fn(|_| vec![0.0; dim]),
            x: vec![0.0; dim],
        }
    }

    /// Coefficients of the continuous extension of the step `x → x_new` of
    /// size `h` whose stages are `k` (k1…k7):
    /// `r_1 = Δ`, `r_2 = h k1 − Δ`, `r_3 = Δ − h k7 − r_2`,
    /// `r_4 = h Σ_j d_j k_j` (Hairer, Nørsett & Wanner, §II.6; `dopri5.f`).
    pub(super) fn coefficients(&mut self, k: &[Vec<f64>; 7], x: &[f64], x_new: &[f64], h: f64) {
        let [k1, _, k3, k4, k5, k6, k7] = k;
        let [r1, r2, r3, r4] = &mut self.r;
        for i in 0..x.len() {
            let diff = x_new[i] - x[i];
            let bspl = h * k1[i] - diff;
            r1[i] = diff;
            r2[i] = bspl;
            r3[i] = diff - h * k7[i] - bspl;
            r4[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    /// `x_n + θ(r_1 + θ'(r_2 + θ(r_3 + θ' r_4)))`, `θ' = 1 − θ`, with `x = x_n` and the
    /// coefficients of [`coefficients`](Self::coefficients).
    pub(super) fn eval(&mut self, x: &[f64], theta: f64) -> &[f64] {
        let theta1 = 1.0 - theta;
        let [r1, r2, r3, r4] = &self.r;
        for i in 0..x.len() {
            self.x[i] =
                x[i] + theta * (r1[i] + theta1 * (r2[i] + theta * (r3[i] + theta1 * r4[i])));
        }
        &self.x
    }
}
