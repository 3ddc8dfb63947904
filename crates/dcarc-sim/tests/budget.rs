//! Bounded work (docs/theory.md §6, "Bounded work"): a run that the
//! integrator cannot follow stops with a typed error naming the cause, after
//! at most the budgeted work, and the budget counts the whole run, not one
//! logging interval. No test here times anything: the work is counted in
//! right-hand-side evaluations.

#[path = "support/toml_edit.rs"]
mod toml_edit;

use dcarc_sim::siso::Scenario;
use dcarc_sim::siso::{simulate, Recording, Setup};
use dcarc_sim::SimError;
use toml_edit::{edited, f, i, s, set, tbl, Edit};

const BASE: &str = include_str!("fixtures/first_order.toml");
const BASE_SAMPLED: &str = include_str!("fixtures/first_order_sampled.toml");

fn setup(base: &str, edits: &[Edit<'_>]) -> Setup {
    let text = edited(base, edits);
    let scn = Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    Setup::new(&scn).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Right-hand-side evaluations Dormand–Prince may spend within `max_steps`
/// attempted steps over `intervals` logging intervals: 6 per step, one more
/// per step for a projection of θ̂, one fresh `k1` per call and one for the
/// first-step heuristic.
fn dp_evals_bound(max_steps: u64, intervals: u64) -> u64 {
    7 * max_steps + intervals + 1
}

/// sin(1e13 x_1) with a constant reference: the up-front check (which
/// counts periods along the reference) has nothing to count, but the state
/// moves from x(0) = 0.3 towards 0 and the term oscillates at ~1e13 rad/s.
fn huge_regressor_frequency(more: &[Edit<'static>]) -> Setup {
    let mut edits = vec![
        set(
            "plant.regressor[1]",
            tbl(&[("kind", s("sin")), ("omega", f(1e13))]),
        ),
        set(
            "reference",
            tbl(&[("kind", s("constant")), ("value", f(0.0))]),
        ),
    ];
    edits.extend_from_slice(more);
    setup(BASE, &edits)
}

#[test]
fn a_huge_regressor_frequency_uses_up_the_budget_and_no_more() {
    // The term is bounded, so the error control settles at a tiny step of
    // ~1e-9 s instead of collapsing: without a whole-run budget the run
    // would take ~1e8 steps.
    let max_steps = 100_000;
    let st = huge_regressor_frequency(&[set("simulation.max_steps", i(max_steps))]);
    let mut rec = Recording::default();
    let e = simulate(&st, &mut rec).unwrap_err();
    let SimError::Budget {
        t,
        max_steps: m,
        rhs_evals,
        ref fastest,
    } = e
    else {
        panic!("expected Budget, got {e:?}");
    };
    assert_eq!(m, max_steps as u64);
    assert!((0.0..0.2).contains(&t), "t = {t}");
    let intervals = rec.t().len() as u64;
    assert!(
        rhs_evals <= dp_evals_bound(m, intervals + 1),
        "{rhs_evals} evaluations for a budget of {m} steps"
    );
    // It did use the budget: at least 6 evaluations per attempted step.
    assert!(rhs_evals >= 6 * m, "{rhs_evals}");
    let term = fastest.as_ref().expect("a suspicious term");
    assert_eq!(term.path, "plant.regressor[1]");
    let shown = e.to_string();
    for w in [
        "the run's step budget simulation.max_steps = 100000 is used up",
        "check the fastest term — plant.regressor[1] (sin of x1, omega = 1e13",
        "mode = \"sampled\"",
        "Or raise simulation.max_steps.",
    ] {
        assert!(shown.contains(w), "`{shown}` should contain `{w}`");
    }
}

#[test]
fn a_huge_regressor_frequency_below_the_step_floor_stops_at_once() {
    // The same scenario with a floor h_min above the step it would need.
    let st = huge_regressor_frequency(&[set("simulation.h_min", f(1e-7))]);
    let e = simulate(&st, &mut Recording::default()).unwrap_err();
    let SimError::StepCollapsed {
        t,
        h,
        h_min,
        rhs_evals,
        ref fastest,
    } = e
    else {
        panic!("expected StepCollapsed, got {e:?}");
    };
    assert_eq!(h_min, 1e-7);
    assert!(h <= h_min * (1.0 + 1e-9), "h = {h:e}");
    assert!((0.0..0.2).contains(&t), "t = {t}");
    // Within the default budget of 2e7 steps, and in fact a tiny part of it.
    assert!(rhs_evals <= dp_evals_bound(20_000_000, 21), "{rhs_evals}");
    assert!(
        rhs_evals < 10_000,
        "{rhs_evals} evaluations before stopping"
    );
    assert_eq!(
        fastest.as_ref().map(|f| f.path.as_str()),
        Some("plant.regressor[1]")
    );
    let shown = e.to_string();
    for w in [
        "integration stopped at t = ",
        "the step size fell to 1.0e-7 s (simulation.h_min = 1e-7)",
        "The right-hand side changes faster than the integrator can follow: check the fastest term — plant.regressor[1] (sin of x1, omega = 1e13",
        "or use mode = \"sampled\".",
    ] {
        assert!(shown.contains(w), "`{shown}` should contain `{w}`");
    }
}

#[test]
fn the_default_step_floor_is_relative_to_the_horizon() {
    for t_end in [0.2, 50.0] {
        let st = setup(BASE, &[set("simulation.t_end", f(t_end))]);
        let dcarc_sim::plan::Timing::Continuous(dcarc_sim::plan::Integrator::DormandPrince(o)) =
            &st.plan.timing
        else {
            panic!("dopri5 expected");
        };
        assert_eq!(o.h_min, 1e-12 * t_end);
        assert_eq!(o.max_steps, dcarc_sim::plan::defaults::MAX_STEPS);
    }
}

#[test]
fn the_step_budget_counts_the_whole_run_not_one_logging_interval() {
    // 200 logging intervals of 1 ms; the whole run needs more than 150
    // attempted steps, no single interval nearly as many.
    let interval = 1e-3;
    let edits = |budget: i64| {
        vec![
            set("simulation.output_interval", f(interval)),
            set("simulation.max_steps", i(budget)),
        ]
    };
    let full = simulate(&setup(BASE, &edits(1_000_000)), &mut Recording::default()).unwrap();
    // 1 fresh k1 per interval and 1 for the first step; 6 or 7 per step.
    let steps_needed = (full.rhs_evaluations - 201) / 6;
    assert!(
        steps_needed > 150,
        "the full run takes {steps_needed} steps"
    );
    let budget = 150;
    let mut rec = Recording::default();
    let e = simulate(&setup(BASE, &edits(budget)), &mut rec).unwrap_err();
    let SimError::Budget {
        t,
        max_steps,
        rhs_evals,
        ref fastest,
    } = e
    else {
        panic!("expected Budget, got {e:?}");
    };
    assert_eq!(max_steps, budget as u64);
    // Many intervals passed before the budget ran out: a per-call limit of
    // 150 steps would never have stopped this run.
    let intervals_done = rec.t().len() as u64;
    assert!(intervals_done > 10, "stopped after {intervals_done} rows");
    assert!(t < 0.2 && t >= (intervals_done - 1) as f64 * interval * (1.0 - 1e-9));
    assert!(rhs_evals <= dp_evals_bound(budget as u64, intervals_done + 1));
    assert!(rhs_evals < full.rhs_evaluations);
    // Nothing in this scenario oscillates faster than the logging grid.
    assert_eq!(*fastest, None);
    let shown = e.to_string();
    assert!(
        shown.contains("simulation.max_steps = 150 is used up"),
        "{shown}"
    );
    assert!(shown.contains("Or raise simulation.max_steps."), "{shown}");
}

#[test]
fn fixed_step_runs_do_exactly_the_work_computed_up_front() {
    // Sampled: 200 samples × 10 substeps = 2000 RK4 steps = 8000 evaluations,
    // exactly at the budget that resolution accepts (1999 is refused).
    let st = setup(BASE_SAMPLED, &[set("simulation.max_steps", i(2000))]);
    let sum = simulate(&st, &mut Recording::default()).unwrap();
    assert_eq!(sum.rhs_evaluations, 4 * 2000);
    // Continuous RK4: 20 intervals of 0.01 s in 100 steps of 1e-4 each; the
    // resolution's estimate (one interval of margin) is 2100.
    let st = setup(
        BASE,
        &[
            set("simulation.integrator", s("rk4")),
            set("simulation.step", f(1e-4)),
            set("simulation.max_steps", i(2100)),
        ],
    );
    let sum = simulate(&st, &mut Recording::default()).unwrap();
    assert_eq!(sum.rhs_evaluations, 4 * 2000);
    assert!(sum.rhs_evaluations <= 4 * 2100);
}
