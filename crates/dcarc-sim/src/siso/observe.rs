//! What a single-input run reports: the terms of a step and the columns of
//! its rows ([`Quantity`]), named and read in one place; the generic rows,
//! observers and recordings of [`crate::sim::observe`] carry them.

use crate::sim::{status_code, Columns, Recording};
use dcarc::Status;

/// The terms of one controller step, whatever the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Terms {
    /// Applied input u.
    pub u: f64,
    /// Unsaturated law output.
    pub alpha: f64,
    /// Model compensation α_f / u_f (PID: 0).
    pub alpha_f: f64,
    /// Linear feedback α_s1 / u_s1 (PID: P + I + D).
    pub alpha_s1: f64,
    /// Nonlinear robust feedback α_s2 / u_s2 (PID: 0).
    pub alpha_s2: f64,
    /// ξ as the controller computed it (PID: −e).
    pub xi: f64,
    /// Robust gain h.
    pub h: f64,
    /// Effective k_s1.
    pub k_s1: f64,
    /// δ_φ used.
    pub delta_phi: f64,
    /// Step outcome.
    pub status: Status,
    /// Adaptation function τ (empty for PID).
    pub tau: Vec<f64>,
    /// The regressor the law used: `φ_d` (DCARC family) or `φ(x)` at the
    /// measured state (ARC, AC); empty for PID.
    pub phi: Vec<f64>,
    /// Backstepping only: `φ_ud = φ_u(x_d, u_d)` (empty otherwise).
    pub phi_ud: Vec<f64>,
    /// Backstepping only: `ϕ_u = φ_ud − (∂α_s/∂ξ)φ_d` of (48) (empty otherwise).
    pub varphi_u: Vec<f64>,
    /// Backstepping (§5) only: `v` and its terms, `z_u`. Then `u` is the
    /// plant's input state and `alpha`, `alpha_f`, `alpha_s1`, `alpha_s2`
    /// are the α layer's (the desired u).
    pub backstepping: Option<BacksteppingTerms>,
}

/// The input-layer terms of the backstepping law (46).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BacksteppingTerms {
    /// The new input v (what the plant receives).
    pub v: f64,
    /// `v_f = ∂α_f/∂t − φ_udᵀθ̂`.
    pub v_f: f64,
    /// `v_s1` of (46).
    pub v_s1: f64,
    /// `v_s2` of (52).
    pub v_s2: f64,
    /// `v_s3` of (54) (sampled: of the clamped update).
    pub v_s3: f64,
    /// `z_u = u − α`.
    pub z_u: f64,
    /// The robust gain `h_u` of (52).
    pub h_u: f64,
    /// `∂α_s/∂ξ`.
    pub d_alpha_s_dxi: f64,
}

impl Terms {
    /// `true` unless the step faulted.
    pub fn is_ok(&self) -> bool {
        !matches!(self.status, Status::Fault(_))
    }
}

/// The state of one logged point, from which the run fills its row.
#[derive(Debug)]
pub(crate) struct RowView<'a> {
    /// Time t.
    pub(crate) t: f64,
    /// `[y_d, ẏ_d, …, y_d^(n)]`.
    pub(crate) y_d: &'a [f64],
    /// True plant state x(t).
    pub(crate) x: &'a [f64],
    /// What the controller measured (equals `x` in continuous mode).
    pub(crate) y_meas: &'a [f64],
    /// θ̂ used at this step (empty for PID).
    pub(crate) theta_hat: &'a [f64],
    /// The controller's output (u and every term).
    pub(crate) terms: &'a Terms,
    /// Lyapunov function value `V(t)` (½z² for n = 1) from the true state; NaN without a guarantee.
    pub(crate) v: f64,
    /// Its Theorem 1–3 envelope.
    pub(crate) v_envelope: f64,
}

/// One quantity of a logged row: a column of `trajectory.csv`, of a
/// [`Recording`] and of the plots, named and read in one place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Quantity {
    /// Time t, s.
    T,
    /// The reference y_d.
    YD,
    /// The output y = x_1 (true).
    Y,
    /// The tracking error e_1 = x_1 − y_d (true).
    E,
    /// The applied input u (backstepping: the plant's input state).
    U,
    /// Model compensation α_f (u_f).
    UF,
    /// Linear robust feedback α_s1 (u_s1).
    US1,
    /// Nonlinear robust feedback α_s2 (u_s2).
    US2,
    /// ξ as the controller computed it.
    Xi,
    /// The robust gain h.
    H,
    /// The effective k_s1.
    KS1,
    /// δ_φ used.
    DeltaPhi,
    /// True state entry x_{i+1}.
    X(usize),
    /// Measured state entry x_{i+1}.
    XMeas(usize),
    /// Estimate θ̂_{i+1}.
    ThetaHat(usize),
    /// Adaptation function τ_{i+1}.
    Tau(usize),
    /// The Lyapunov function V from the true state (NaN without a guarantee).
    V,
    /// Its Theorem 1–4 part A envelope.
    VEnvelope,
    /// The step status: 0 ok, 1 saturated, 2 fault (the CSV writes the word).
    Status,
    /// Backstepping: the new input v.
    VIn,
    /// Backstepping: v_f.
    VF,
    /// Backstepping: v_s1.
    VS1,
    /// Backstepping: v_s2.
    VS2,
    /// Backstepping: v_s3.
    VS3,
    /// Backstepping: z_u = u − α.
    ZU,
}

impl Quantity {
    /// The columns of a run with `n` states and `p` parameters, in the order
    /// of `trajectory.csv`.
    pub fn columns(n: usize, p: usize, backstepping: bool) -> Vec<Quantity> {
        use Quantity::*;
        let mut c = vec![T, YD, Y, E, U, UF, US1, US2, Xi, H, KS1, DeltaPhi];
        c.extend((0..n).map(X));
        c.extend((0..n).map(XMeas));
        c.extend((0..p).map(ThetaHat));
        c.extend((0..p).map(Tau));
        c.extend([V, VEnvelope, Status]);
        if backstepping {
            c.extend([VIn, VF, VS1, VS2, VS3, ZU]);
        }
        c
    }

    /// The column name (`x1`, `theta_hat2`, … count from 1). The new input
    /// of backstepping is `v_in`: `v` is the Lyapunov function.
    pub fn name(self) -> String {
        use Quantity::*;
        let name = match self {
            X(i) => return format!("x{}", i + 1),
            XMeas(i) => return format!("x{}_meas", i + 1),
            ThetaHat(i) => return format!("theta_hat{}", i + 1),
            Tau(i) => return format!("tau{}", i + 1),
            T => "t",
            YD => "y_d",
            Y => "y",
            E => "e",
            U => "u",
            UF => "u_f",
            US1 => "u_s1",
            US2 => "u_s2",
            Xi => "xi",
            H => "h",
            KS1 => "k_s1",
            DeltaPhi => "delta_phi",
            V => "v",
            VEnvelope => "v_envelope",
            Status => "status",
            VIn => "v_in",
            VF => "v_f",
            VS1 => "v_s1",
            VS2 => "v_s2",
            VS3 => "v_s3",
            ZU => "z_u",
        };
        name.to_string()
    }
}

impl crate::sim::Quantity for Quantity {
    fn is_status(self) -> bool {
        self == Quantity::Status
    }
}

/// The columns of a single-input run with `n` states, `p` parameters and
/// (`backstepping`) the input layer's terms, named.
pub fn columns(n: usize, p: usize, backstepping: bool) -> Columns<Quantity> {
    let q = Quantity::columns(n, p, backstepping);
    let names = q.iter().map(|c| c.name()).collect();
    Columns::new(q, names)
}

impl RowView<'_> {
    /// Writes the value of every column into `values`.
    pub(crate) fn fill(&self, columns: &Columns<Quantity>, values: &mut Vec<f64>) {
        values.clear();
        values.extend(columns.quantities().iter().map(|&q| self.value(q)));
    }

    /// The value of `q` in this row (NaN for a backstepping quantity of
    /// another law or an index out of range).
    pub(crate) fn value(&self, q: Quantity) -> f64 {
        use Quantity::*;
        let o = self.terms;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        let bs = |f: fn(&BacksteppingTerms) -> f64| o.backstepping.as_ref().map_or(f64::NAN, f);
        match q {
            T => self.t,
            YD => self.y_d[0],
            Y => self.x[0],
            E => self.x[0] - self.y_d[0],
            U => o.u,
            UF => o.alpha_f,
            US1 => o.alpha_s1,
            US2 => o.alpha_s2,
            Xi => o.xi,
            H => o.h,
            KS1 => o.k_s1,
            DeltaPhi => o.delta_phi,
            X(i) => at(self.x, i),
            XMeas(i) => at(self.y_meas, i),
            ThetaHat(i) => at(self.theta_hat, i),
            Tau(i) => at(&o.tau, i),
            V => self.v,
            VEnvelope => self.v_envelope,
            Status => status_code(o.status),
            VIn => bs(|b| b.v),
            VF => bs(|b| b.v_f),
            VS1 => bs(|b| b.v_s1),
            VS2 => bs(|b| b.v_s2),
            VS3 => bs(|b| b.v_s3),
            ZU => bs(|b| b.z_u),
        }
    }
}

macro_rules! named_columns {
    ($($(#[doc = $doc:literal])* $name:ident => $q:ident,)*) => {
        $(
            $(#[doc = $doc])*
            pub fn $name(&self) -> &[f64] {
                self.column(Quantity::$q)
            }
        )*
    };
}

/// The columns of a single-input recording by name.
impl Recording<Quantity> {
    /// Number of parameters `p` recorded (0 for PID).
    pub fn num_params(&self) -> usize {
        self.columns()
            .iter()
            .filter(|q| matches!(q, Quantity::ThetaHat(_)))
            .count()
    }

    /// θ̂_{i+1} over time.
    pub fn theta_hat(&self, i: usize) -> &[f64] {
        self.column(Quantity::ThetaHat(i))
    }

    /// θ̂_1, θ̂_2, … over time.
    pub fn theta_hats(&self) -> impl Iterator<Item = &[f64]> {
        (0..self.num_params()).map(|i| self.theta_hat(i))
    }

    named_columns! {
        /// Reference y_d.
        y_d => YD,
        /// Output y = x_1.
        y => Y,
        /// Tracking error e_1 = x_1 − y_d (true).
        e => E,
        /// Applied input u.
        u => U,
        /// α_f (u_f).
        alpha_f => UF,
        /// α_s1 (u_s1).
        alpha_s1 => US1,
        /// α_s2 (u_s2).
        alpha_s2 => US2,
        /// ξ as the controller computed it.
        xi => Xi,
        /// Robust gain h.
        h => H,
        /// Effective k_s1.
        k_s1 => KS1,
        /// Lyapunov function V.
        v => V,
        /// Its envelope.
        v_envelope => VEnvelope,
        /// Backstepping: the new input v (empty otherwise).
        v_in => VIn,
        /// Backstepping: v_f.
        v_f => VF,
        /// Backstepping: v_s1.
        v_s1 => VS1,
        /// Backstepping: v_s2.
        v_s2 => VS2,
        /// Backstepping: v_s3.
        v_s3 => VS3,
        /// Backstepping: z_u = u − α.
        z_u => ZU,
    }
}
