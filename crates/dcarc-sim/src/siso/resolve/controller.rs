//! `[controller]`: the rules of every law and its resolution into a
//! law-tagged [`ControllerPlan`].

use crate::error::FieldError;
use crate::plan::PhiDSource;
use crate::rules::*;
use crate::rules::{LawKey, LawKeys, Readers};
use crate::scenario::{design_field_error, RobustFormSpec};
use crate::siso::plan::{
    BacksteppingPlan, CompensatorPlan, ControllerPlan, DeltaPhiPlan, InputPlan, LawKind, LawPlan,
    NormalFormPlan, PartialsSpec, PidPlan, PlantPlan, Structure,
};
use crate::siso::scenario::{CompensatorSpec, ControllerSpec, DeltaPhiSpec, HBoundSpec, PlantSpec};
use dcarc::pid::PidGains;
use dcarc::{DeltaPhi, Gains, HBound, RegressorSource, RobustForm};

/// Checks `[controller]` (and, for the backstepping law, `[plant.input]`)
/// against the plant and returns the law-tagged plan with the resolved input
/// layer.
pub(super) fn resolve_controller(
    c: &ControllerSpec,
    spec: &PlantSpec,
    pl: &PlantPlan,
) -> Result<(ControllerPlan, Option<InputPlan>), FieldError> {
    let n = pl.order;
    if c.law != LawKind::DcarcBackstepping {
        check_no_input_layer(spec)?;
    }
    check_law_specific_keys(c)?;
    check_pid_table(c, n)?;
    let (k, epsilon) = check_gains(c, pl.theta.len())?;
    check_delta_phi(c, n)?;
    check_structure(c, n)?;
    check_start_and_limits(c, pl)?;
    let Some((input, epsilon_u)) = check_backstepping(c, spec)? else {
        let plan = match c.law {
            LawKind::Pid => ControllerPlan::Pid(resolve_pid(c, n)?),
            _ => ControllerPlan::Law(resolve_law(c, pl, k, epsilon)),
        };
        return Ok((plan, None));
    };
    let law = resolve_law(c, pl, k, epsilon);
    let plan = BacksteppingPlan {
        alpha: law,
        epsilon_u,
        k_su: c.k_su,
        robust_u: robust_form(c.robust_u.unwrap_or_default()),
        h_u_bound: h_bound(c.h_u_bound.unwrap_or_default(), c.h_u_given),
        delta_phi_u3: c.delta_phi_u3.unwrap_or(0.0),
        delta_phi_u4: c.delta_phi_u4.unwrap_or(0.0),
        d_1: c.d_1,
        d_2: c.d_2,
        d_3: c.d_3,
        alpha_s_xi_bound: c.alpha_s_xi_bound,
        partials: c.partials_method(),
    };
    Ok((ControllerPlan::Backstepping(plan), Some(input)))
}

/// The `[controller]` keys that not every law reads, and the laws that read
/// them: the one place these rules live. Such a key given to a law that does
/// not read it is refused, naming the key and the law; a study drops a base's
/// such keys for a compared law that does not read them.
pub(crate) const LAW_KEYS: LawKeys<LawKind> = {
    use LawKind::{DcarcBackstepping as Bs, Pid};
    const ARC_FAMILY: Readers<LawKind> = Readers::AllBut(&[Pid]);
    const BACKSTEPPING: Readers<LawKind> = Readers::Only(&[Bs]);
    const fn key(key: &'static str, readers: Readers<LawKind>) -> LawKey<LawKind> {
        LawKey {
            key,
            readers,
            required_by: &[],
        }
    }
    LawKeys(&[
        key("k", ARC_FAMILY),
        key("epsilon", ARC_FAMILY),
        key("gamma", ARC_FAMILY),
        key("k_s1", ARC_FAMILY),
        key("delta_phi", ARC_FAMILY),
        key("delta_phi_value", ARC_FAMILY),
        key("phi_d", ARC_FAMILY),
        key("theta_hat0", ARC_FAMILY),
        key("pid", Readers::Only(&[Pid])),
        key("epsilon_u", BACKSTEPPING),
        key("k_su", BACKSTEPPING),
        key("d_1", BACKSTEPPING),
        key("d_2", BACKSTEPPING),
        key("d_3", BACKSTEPPING),
        key("robust_u", BACKSTEPPING),
        key("h_u_bound", BACKSTEPPING),
        key("h_u_given", BACKSTEPPING),
        key("delta_phi_u3", BACKSTEPPING),
        key("delta_phi_u4", BACKSTEPPING),
        key("alpha_s_xi_bound", BACKSTEPPING),
        key("partials", BACKSTEPPING),
    ])
};

/// `true` if `law` reads the `[controller]` key `key` ([`LAW_KEYS`]; every
/// key outside the table).
pub fn law_reads(law: LawKind, key: &str) -> bool {
    LAW_KEYS.reads(law, key)
}

/// Refuses the keys of [`LAW_KEYS`] that `c.law` does not read.
fn check_law_specific_keys(c: &ControllerSpec) -> Result<(), FieldError> {
    LAW_KEYS.refuse_unread(c.law, |k| c.given(k))
}

/// A key that goes with one choice of another (`h_given` with
/// `h_bound = "given"`): required with it, refused without it (the value
/// shown by `shown`). Returns the value when it is to be checked.
fn paired<'a, T, D: std::fmt::Display>(
    key: &str,
    value: Option<&'a T>,
    choice: &str,
    chosen: bool,
    shown: impl Fn(&T) -> D,
) -> Result<Option<&'a T>, FieldError> {
    let path = format!("controller.{key}");
    match (chosen, value) {
        (true, None) => Err(FieldError::new(
            path,
            "(missing)",
            format!("required when {choice}"),
        )),
        (false, Some(v)) => Err(FieldError::new(
            path,
            shown(v),
            format!("only allowed with {choice}"),
        )),
        (_, v) => Ok(v),
    }
}

/// `controller.X (missing): required for law = …`.
fn need(c: &ControllerSpec, field: &str) -> FieldError {
    FieldError::new(
        format!("controller.{field}"),
        "(missing)",
        format!("required for law = {:?}", c.law.name()),
    )
}

/// `[controller.pid]` and the keys PID does not use.
fn check_pid_table(c: &ControllerSpec, n: usize) -> Result<(), FieldError> {
    if c.law == LawKind::Pid {
        let Some(ps) = &c.pid else {
            return Err(need(c, "pid"));
        };
        if n > 2 {
            return Err(FieldError::new(
                "controller.law",
                "\"pid\"",
                format!("a PID controls plants of order 1 or 2; this plant has order {n}"),
            ));
        }
        match (ps.omega, ps.kp) {
            (Some(w), None) => positive("controller.pid.omega", w)?,
            (None, Some(kp)) => {
                non_negative("controller.pid.kp", kp)?;
                for (f, v) in [("ki", ps.ki), ("kd", ps.kd)] {
                    if let Some(v) = v {
                        non_negative(&format!("controller.pid.{f}"), v)?;
                    }
                }
            }
            (Some(_), Some(kp)) => {
                return Err(FieldError::new(
                    "controller.pid.kp",
                    kp,
                    "give either omega (tuning rule) or explicit gains, not both",
                ))
            }
            (None, None) => {
                return Err(FieldError::new(
                    "controller.pid",
                    "{}",
                    "needs omega (tuning rule) or kp",
                ))
            }
        }
        if ps.omega.is_some() && (ps.ki.is_some() || ps.kd.is_some()) {
            return Err(FieldError::new(
                "controller.pid",
                "omega with ki/kd",
                "give either omega (tuning rule) or explicit gains, not both",
            ));
        }
        for (f, v) in [("t_f", ps.t_f), ("t_t", ps.t_t)] {
            if let Some(v) = v {
                positive(&format!("controller.pid.{f}"), v)?;
            }
        }
    }
    Ok(())
}

/// `k`, `ε`, `k_s1`, Γ and `h_given`; returns `(k, ε)` (1 for PID, which uses neither).
fn check_gains(c: &ControllerSpec, p: usize) -> Result<(f64, f64), FieldError> {
    let k = if c.law == LawKind::Pid {
        1.0
    } else {
        c.k.ok_or_else(|| need(c, "k"))?
    };
    let epsilon = if c.law == LawKind::Pid {
        1.0
    } else {
        c.epsilon.ok_or_else(|| need(c, "epsilon"))?
    };
    positive("controller.k", k)?;
    positive("controller.epsilon", epsilon)?;
    if let Some(k) = c.k_s1 {
        positive("controller.k_s1", k)?;
    }
    if c.law != LawKind::Pid {
        let gamma = c.gamma.as_ref().ok_or_else(|| need(c, "gamma"))?;
        len("controller.gamma", gamma, p, "one per parameter")?;
        each("controller.gamma", gamma, non_negative)?;
    }
    let given = c.h_bound == HBoundSpec::Given;
    let h = c.h_given.as_ref();
    if let Some(&h) = paired("h_given", h, "h_bound = \"given\"", given, |h: &f64| *h)? {
        non_negative("controller.h_given", h)?;
    }
    Ok((k, epsilon))
}

/// δ_φ (10)/(23): the option, its constant and the catalogue's region margin.
fn check_delta_phi(c: &ControllerSpec, n: usize) -> Result<(), FieldError> {
    let constant = c.delta_phi == DeltaPhiSpec::Constant;
    let value = c.delta_phi_value.as_ref();
    let shown = |d: &Vec<f64>| format!("{d:?}");
    if let Some(d) = paired(
        "delta_phi_value",
        value,
        "delta_phi = \"constant\"",
        constant,
        shown,
    )? {
        len(
            "controller.delta_phi_value",
            d,
            n,
            "one per state: |phi~ theta| <= delta_phi^T |e| (23)",
        )?;
        each("controller.delta_phi_value", d, non_negative)?;
    }
    let nc = c.compensator.len();
    let first_order_law = n == 1 && nc == 0;
    let uses_delta_phi = matches!(c.law, LawKind::Dcarc | LawKind::Drc);
    if c.delta_phi == DeltaPhiSpec::Computed && !first_order_law && uses_delta_phi {
        return Err(FieldError::new(
            "controller.delta_phi",
            "\"computed\"",
            "the on-line delta_phi (docs/theory.md §3 option 2) exists only for n = 1 without compensator; use \"catalogue\" or \"constant\"",
        ));
    }
    if let Some(m) = &c.region_margin {
        len("controller.region_margin", m, n, "one per state")?;
        each("controller.region_margin", m, non_negative)?;
    }
    Ok(())
}

/// The normal form's `L̄` (25), compensator (24), `Q_ξ` (30) and `k_Q` (34).
fn check_structure(c: &ControllerSpec, n: usize) -> Result<(), FieldError> {
    let nc = c.compensator.len();
    match (&c.l_bar, n) {
        (None, 1) => {}
        (None, _) => {
            return Err(FieldError::new(
                "controller.l_bar",
                "(missing)",
                format!("required for order n = {n}: n - 1 = {} entries", n - 1),
            ))
        }
        (Some(l), _) => {
            len(
                "controller.l_bar",
                l,
                n - 1,
                "n - 1 entries [l_1 … l_(n-1)] of (25)",
            )?;
            each("controller.l_bar", l, finite)?;
        }
    }
    match &c.compensator {
        CompensatorSpec::None {} => {}
        CompensatorSpec::Integrator { k_i } => finite("controller.compensator.k_i", *k_i)?,
        CompensatorSpec::StateSpace { a, b, c: cc } => {
            if b.is_empty() || b.len() > 4 {
                return Err(FieldError::new(
                    "controller.compensator.b",
                    format!("{b:?}"),
                    "n_c = length of b must be in 1..=4",
                ));
            }
            each("controller.compensator.b", b, finite)?;
            len(
                "controller.compensator.c",
                cc,
                b.len(),
                "n_c entries (the length of b)",
            )?;
            each("controller.compensator.c", cc, finite)?;
            if a.len() != b.len() {
                return Err(FieldError::new(
                    "controller.compensator.a",
                    format!("{} rows", a.len()),
                    format!("A_c must be square n_c x n_c = {0} x {0}", b.len()),
                ));
            }
            for (i, row) in a.iter().enumerate() {
                len(
                    &format!("controller.compensator.a[{i}]"),
                    row,
                    b.len(),
                    "A_c must be square n_c x n_c",
                )?;
                each(&format!("controller.compensator.a[{i}]"), row, finite)?;
            }
        }
    }
    let nx = nc + n - 1;
    if let Some(q) = &c.q_xi {
        if q.len() != nx {
            return Err(FieldError::new(
                "controller.q_xi",
                format!("{} rows", q.len()),
                format!("Q_xi must be (n_c + n - 1) x (n_c + n - 1) = {nx} x {nx}"),
            ));
        }
        for (i, row) in q.iter().enumerate() {
            len(
                &format!("controller.q_xi[{i}]"),
                row,
                nx,
                "Q_xi must be square",
            )?;
            each(&format!("controller.q_xi[{i}]"), row, finite)?;
            for j in 0..i {
                if (q[i][j] - q[j][i]).abs() > 1e-12 * (1.0 + q[i][j].abs()) {
                    return Err(FieldError::new(
                        format!("controller.q_xi[{i}][{j}]"),
                        q[i][j],
                        format!("Q_xi must be symmetric: q_xi[{j}][{i}] = {}", q[j][i]),
                    ));
                }
            }
        }
    }
    if let Some(kq) = c.k_q {
        positive("controller.k_q", kq)?;
    }
    Ok(())
}

/// θ̂(0) inside the box and the actuator limits.
fn check_start_and_limits(c: &ControllerSpec, pl: &PlantPlan) -> Result<(), FieldError> {
    let p = pl.theta.len();
    if let Some(th) = &c.theta_hat0 {
        len("controller.theta_hat0", th, p, "one per parameter")?;
        each("controller.theta_hat0", th, finite)?;
        for i in 0..p {
            if th[i] < pl.theta_min[i] || th[i] > pl.theta_max[i] {
                return Err(FieldError::new(
                    format!("controller.theta_hat0[{i}]"),
                    th[i],
                    format!(
                        "must lie in [theta_min, theta_max] = [{}, {}]",
                        pl.theta_min[i], pl.theta_max[i]
                    ),
                ));
            }
        }
    }
    if let Some(ul) = &c.u_limits {
        len("controller.u_limits", ul, 2, "[u_min, u_max]")?;
        let (lo, hi) = (ul[0], ul[1]);
        finite("controller.u_limits[0]", lo)?;
        finite("controller.u_limits[1]", hi)?;
        if lo >= hi {
            return Err(FieldError::new(
                "controller.u_limits",
                format!("[{lo}, {hi}]"),
                "must satisfy u_min < u_max",
            ));
        }
    }
    Ok(())
}

fn robust_form(f: RobustFormSpec) -> RobustForm {
    match f {
        RobustFormSpec::Tanh => RobustForm::Tanh,
        RobustFormSpec::Quadratic => RobustForm::Quadratic,
    }
}

fn h_bound(b: HBoundSpec, given: Option<f64>) -> HBound<f64> {
    match b {
        HBoundSpec::Elementwise => HBound::Elementwise,
        HBoundSpec::Norm => HBound::Norm,
        HBoundSpec::Given => HBound::Given(given.unwrap_or(0.0)),
    }
}

/// PID gains from `omega` (the pole-placement rule) or explicit gains, with
/// the defaults of T_f and T_t derived from them.
fn resolve_pid(c: &ControllerSpec, n: usize) -> Result<PidPlan, FieldError> {
    let ps = c.pid.clone().unwrap_or_default();
    let mut g = match ps.omega {
        Some(w) => {
            PidGains::pole_placement(n, w).map_err(|e| design_field_error("controller.pid", e))?
        }
        None => {
            let kp = ps.kp.unwrap_or(0.0);
            let ki = ps.ki.unwrap_or(0.0);
            let kd = ps.kd.unwrap_or(0.0);
            let ti = if ki > 0.0 { kp / ki } else { 1.0 };
            let td = if kp > 0.0 { kd / kp } else { 0.0 };
            PidGains {
                kp,
                ki,
                kd,
                t_f: (td / 10.0).max(1e-4),
                t_t: if td > 0.0 { (ti * td).sqrt() } else { ti },
                u_limits: None,
            }
        }
    };
    if let Some(v) = ps.t_f {
        g.t_f = v;
    }
    if let Some(v) = ps.t_t {
        g.t_t = v;
    }
    g.u_limits = c.u_limits.as_ref().map(|v| (v[0], v[1]));
    Ok(PidPlan { gains: g })
}

/// An ARC-family law (or the backstepping law's α layer), resolved.
fn resolve_law(c: &ControllerSpec, pl: &PlantPlan, k: f64, epsilon: f64) -> LawPlan {
    let (n, p) = (pl.order, pl.theta.len());
    let plain_adaptive = matches!(c.law, LawKind::Ac | LawKind::Dcac);
    let gamma = match c.law {
        LawKind::Drc => vec![0.0; p],
        _ => c.gamma.clone().unwrap_or_else(|| vec![0.0; p]),
    };
    let gains = Gains {
        k,
        epsilon,
        k_s1: c.k_s1,
        robust: if plain_adaptive {
            RobustForm::Off
        } else {
            robust_form(c.robust)
        },
        h_bound: h_bound(c.h_bound, c.h_given),
    };
    let source = match c.law {
        LawKind::Arc | LawKind::Ac => RegressorSource::Measured,
        _ => RegressorSource::Desired,
    };
    let nc = c.compensator.len();
    let structure = if n == 1 && nc == 0 && c.law != LawKind::DcarcBackstepping {
        // Plain adaptive control has no φ̃ domination: k_s1 = k.
        let delta_phi = match (plain_adaptive, c.delta_phi) {
            (true, _) => DeltaPhi::Constant(0.0),
            (false, DeltaPhiSpec::Computed) => DeltaPhi::Computed,
            (false, DeltaPhiSpec::Catalogue) => DeltaPhi::Model,
            (false, DeltaPhiSpec::Constant) => {
                DeltaPhi::Constant(c.delta_phi_value.as_ref().map_or(0.0, |v| v[0]))
            }
        };
        Structure::FirstOrder { delta_phi }
    } else {
        let (a, b, cc) = c.compensator.matrices();
        let nx = nc + n - 1;
        let delta_phi = match (source, plain_adaptive, c.delta_phi) {
            (RegressorSource::Measured, _, _) | (_, true, _) => DeltaPhiPlan::Zero,
            (_, _, DeltaPhiSpec::Constant) => {
                DeltaPhiPlan::Constant(c.delta_phi_value.clone().unwrap_or_else(|| vec![0.0; n]))
            }
            _ => DeltaPhiPlan::Catalogue {
                margin: c.region_margin.clone(),
            },
        };
        Structure::NormalForm(NormalFormPlan {
            l_bar: c.l_bar.clone().unwrap_or_default(),
            compensator: CompensatorPlan { a, b, c: cc },
            q_xi: c.q_xi.clone().unwrap_or_else(|| {
                (0..nx)
                    .map(|i| (0..nx).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
                    .collect()
            }),
            k_q: c.k_q,
            delta_phi,
        })
    };
    // The midpoint exactly as `ParamBox::midpoint` computes it.
    let theta_hat0 = c.theta_hat0.clone().unwrap_or_else(|| {
        (0..p)
            .map(|i| (pl.theta_min[i] + pl.theta_max[i]) * 0.5)
            .collect()
    });
    LawPlan {
        law: c.law,
        source,
        gains,
        gamma,
        theta_hat0,
        projection: !plain_adaptive,
        u_limits: c.u_limits.as_ref().map(|v| (v[0], v[1])),
        structure,
    }
}

/// The rules of the backstepping law (§5) and of `[plant.input]`; returns
/// the resolved input layer (`None` for every other law).
/// With the input layer comes the validated ε_u.
fn check_backstepping(
    c: &ControllerSpec,
    pl: &PlantSpec,
) -> Result<Option<(InputPlan, f64)>, FieldError> {
    if c.law != LawKind::DcarcBackstepping {
        return Ok(None);
    }
    let input = check_input_layer(pl)?;
    let epsilon_u = check_backstepping_gains(c, &input)?;
    Ok(Some((input, epsilon_u)))
}

/// A law other than backstepping: no `[plant.input]` (its keys are checked
/// by [`check_law_specific_keys`]).
fn check_no_input_layer(pl: &PlantSpec) -> Result<(), FieldError> {
    if pl.input.is_some() {
        return Err(FieldError::new(
            "plant.input",
            "(given)",
            "input dynamics (42)-(43) are only simulated with law = \"dcarc_backstepping\"",
        ));
    }
    Ok(())
}

/// `[plant.input]`, the input layer (42)–(43), resolved.
fn check_input_layer(pl: &PlantSpec) -> Result<InputPlan, FieldError> {
    let (n, p) = (pl.order, pl.regressor.len());
    let Some(inp) = &pl.input else {
        return Err(FieldError::new(
            "plant.input",
            "(missing)",
            "law = \"dcarc_backstepping\" needs the input dynamics (43): a [plant.input] table",
        ));
    };
    if inp.regressor.len() != p {
        return Err(FieldError::new(
            "plant.input.regressor",
            format!("{} terms", inp.regressor.len()),
            format!(
                "must have p = {p} terms, one per parameter in the order of plant.regressor \
                 (the same theta in both layers; use {{ kind = \"zero\" }} where theta_i does not enter)"
            ),
        ));
    }
    for (i, t) in inp.regressor.iter().enumerate() {
        t.validate_input_layer(&format!("plant.input.regressor[{i}]"), n)?;
    }
    inp.disturbance.validate("plant.input.disturbance")?;
    if let Some(d) = inp.delta_u {
        non_negative("plant.input.delta_u", d)?;
    }
    if let Some(u0) = inp.u0 {
        finite("plant.input.u0", u0)?;
    }
    Ok(InputPlan {
        regressor: inp.regressor.clone(),
        disturbance: inp.disturbance.clone(),
        delta_u: inp.delta_u.unwrap_or_else(|| inp.disturbance.bound()),
        u0: inp.u0,
    })
}

/// ε_u (returned), k_su, d_1–d_3, h_u, δ_φu3/δ_φu4, the partials and what §5
/// does not support.
fn check_backstepping_gains(c: &ControllerSpec, input: &InputPlan) -> Result<f64, FieldError> {
    let eps_u = c.epsilon_u.ok_or_else(|| {
        FieldError::new(
            "controller.epsilon_u",
            "(missing)",
            "required for law = \"dcarc_backstepping\" (epsilon_u > 0 of (51))",
        )
    })?;
    positive("controller.epsilon_u", eps_u)?;
    for (f, v) in [
        ("k_su", c.k_su),
        ("d_1", c.d_1),
        ("d_2", c.d_2),
        ("d_3", c.d_3),
    ] {
        if let Some(v) = v {
            positive(&format!("controller.{f}"), v)?;
        }
    }
    let given = c.h_u_bound.unwrap_or_default() == HBoundSpec::Given;
    let h_u = c.h_u_given.as_ref();
    if let Some(&h) = paired(
        "h_u_given",
        h_u,
        "h_u_bound = \"given\"",
        given,
        |h: &f64| *h,
    )? {
        non_negative("controller.h_u_given", h)?;
    }
    let varying = input.regressor.iter().any(|t| t.is_varying());
    for (f, v) in [
        ("delta_phi_u3", c.delta_phi_u3),
        ("delta_phi_u4", c.delta_phi_u4),
    ] {
        match v {
            Some(v) => non_negative(&format!("controller.{f}"), v)?,
            None if varying => {
                return Err(FieldError::new(
                    format!("controller.{f}"),
                    "(missing)",
                    "required when an input-layer term depends on x or u: \
                     |phi_u~ theta| <= delta_phi_u3 ||x_e|| + delta_phi_u4 |z_u| (44)-(45)",
                ))
            }
            None => {}
        }
    }
    if let Some(b) = c.alpha_s_xi_bound {
        non_negative("controller.alpha_s_xi_bound", b)?;
    }
    let h_given = c.h_bound == HBoundSpec::Given;
    match c.partials_method() {
        PartialsSpec::ClosedForm if !h_given => {
            return Err(FieldError::new(
                "controller.partials",
                "\"closed_form\"",
                "closed-form partials of alpha_s need constant gains: h_bound = \"given\" \
                 (or use partials = \"autodiff\")",
            ))
        }
        _ => {}
    }
    if !h_given && c.alpha_s_xi_bound.is_none() {
        return Err(FieldError::new(
            "controller.alpha_s_xi_bound",
            "(missing)",
            "required when h_bound is not \"given\": (55) needs a bound on |d alpha_s / d xi| \
             over the operating region",
        ));
    }
    if c.delta_phi == DeltaPhiSpec::Computed {
        return Err(FieldError::new(
            "controller.delta_phi",
            "\"computed\"",
            "law = \"dcarc_backstepping\" uses the normal-form alpha layer (33): \
             use \"catalogue\" or \"constant\"",
        ));
    }
    if c.u_limits.is_some() {
        return Err(FieldError::new(
            "controller.u_limits",
            "(given)",
            "not supported with law = \"dcarc_backstepping\" (u is a plant state; v is not limited)",
        ));
    }
    if c.phi_d == PhiDSource::Table {
        return Err(FieldError::new(
            "controller.phi_d",
            "\"table\"",
            "not supported with law = \"dcarc_backstepping\" (phi_d and its rate are evaluated on-line)",
        ));
    }
    Ok(eps_u)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `given` knows every key of [`LAW_KEYS`]: a table that sets the key alone
    /// (to a value other than its default) is given it, one without it is not.
    #[test]
    fn every_law_key_is_seen_when_given() {
        let value = |key: &str| match key {
            "gamma" | "theta_hat0" | "delta_phi_value" => "[1.0]",
            "pid" => "{ omega = 1.0 }",
            "delta_phi" => "\"constant\"",
            "phi_d" => "\"table\"",
            "robust_u" => "\"quadratic\"",
            "h_u_bound" => "\"norm\"",
            "partials" => "\"autodiff\"",
            _ => "1.0",
        };
        let none: ControllerSpec = toml::from_str("law = \"pid\"").unwrap();
        for k in LAW_KEYS.0 {
            let text = format!("law = \"pid\"\n{} = {}", k.key, value(k.key));
            let spec: ControllerSpec = toml::from_str(&text).unwrap();
            assert!(spec.given(k.key), "{}", k.key);
            assert!(!none.given(k.key), "{}", k.key);
        }
    }
}
