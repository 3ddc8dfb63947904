//! The public shape of the core: named design results, the const-size
//! aliases, `into_dyn`, and the typed parameter of a refusal.

use dcarc::nalgebra::{Dyn, Vector2, U2};
use dcarc::{
    design, AdaptationRate, Compensator, DController, DeltaPhi, DesignError, FirstOrderController,
    Gains, Model, NormalFormSpec, Param, ParamBox, RegressorSource, StepInput,
};

/// φ(x) = [1, x_n], δ = 0.1 (n = 1 or 2).
#[derive(Debug, Clone)]
struct Lin;
impl Model<f64> for Lin {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = 1.0;
        phi[1] = x[x.len() - 1];
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.1
    }
}

fn first_spec(k_s1: Option<f64>) -> design::FirstOrderSpec<f64, U2> {
    design::FirstOrderSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(Vector2::new(-1.0, -2.0), Vector2::new(1.0, 2.0)).unwrap(),
        gamma: AdaptationRate::new(Vector2::new(10.0, 10.0)).unwrap(),
        gains: Gains {
            k_s1,
            ..Gains::new(2.0, 0.1)
        },
        delta_phi: DeltaPhi::Constant(0.5),
    }
}

#[test]
fn into_dyn_steps_bit_for_bit_like_the_const_controller() {
    let c: FirstOrderController<f64, Lin, 2> = design::first_order(Lin, first_spec(None))
        .unwrap()
        .controller;
    let d: DController<f64, Lin> = c.clone().into_dyn();
    assert_eq!((d.order(), d.num_params(), d.compensator_len()), (1, 2, 0));
    let mut sc = c.initial_state(&[0.5, -1.0], &[0.5], &[0.2]).unwrap();
    let mut sd = d.initial_state(&[0.5, -1.0], &[0.5], &[0.2]).unwrap();
    let (mut oc, mut od) = (c.new_output(), d.new_output());
    let mut x = 0.5;
    for k in 0..200 {
        let t = k as f64 * 1e-2;
        let y_d = [t.sin(), t.cos()];
        let input = StepInput {
            t,
            x: &[x],
            y_d: &y_d,
            phi_d: None,
        };
        let uc = c.step(&mut sc, &input, 1e-2, &mut oc);
        let ud = d.step(&mut sd, &input, 1e-2, &mut od);
        assert_eq!(uc.to_bits(), ud.to_bits(), "step {k}");
        for i in 0..2 {
            assert_eq!(sc.theta_hat[i].to_bits(), sd.theta_hat[i].to_bits());
        }
        x += 1e-2 * (0.3 + 0.5 * x + uc);
    }
}

#[test]
fn refusals_carry_the_parameter_to_change() {
    // (12) k_s1 >= k + δ_φ = 2.5, given 2.4.
    let e = design::first_order(Lin, first_spec(Some(2.4))).unwrap_err();
    assert_eq!(e.param(), Some(Param::KS1));
    assert_eq!(
        e.to_string(),
        "design condition (12) k_s1 >= k + delta_phi fails: lhs = 2.4, rhs = 2.5"
    );
    // An invalid ε.
    let mut s = first_spec(None);
    s.gains.epsilon = -1.0;
    let e = design::first_order(Lin, s).unwrap_err();
    assert!(matches!(
        e,
        DesignError::InvalidValue {
            param: Param::Epsilon,
            ..
        }
    ));
    assert_eq!(e.to_string(), "epsilon = -1: must be finite and > 0");
    // The box and Γ.
    let e = ParamBox::new(Vector2::new(1.0, 0.0), Vector2::new(1.0, 1.0)).unwrap_err();
    assert_eq!(e.param(), Some(Param::ThetaMax));
    let e = AdaptationRate::new(Vector2::new(1.0, -1.0)).unwrap_err();
    assert_eq!(e.param(), Some(Param::Gamma));
    assert_eq!(
        e.to_string(),
        "gamma[1] = -1: must be finite and >= 0 (0 switches adaptation of that parameter off)"
    );
    // Actuator limits.
    let c = design::first_order(Lin, first_spec(None))
        .unwrap()
        .controller;
    let e = c.with_input_limits(Some((1.0, -1.0))).unwrap_err();
    assert_eq!(e.param(), Some(Param::ULimits));
    // k_Q of (34) and the compensator of the normal form.
    let spec = |k_q, c_c: f64| NormalFormSpec {
        source: RegressorSource::Desired,
        theta_box: ParamBox::new(
            dcarc::nalgebra::DVector::from_vec(vec![-1.0, -2.0]),
            dcarc::nalgebra::DVector::from_vec(vec![1.0, 2.0]),
        )
        .unwrap(),
        gamma: AdaptationRate::new(dcarc::nalgebra::DVector::from_vec(vec![1.0, 1.0])).unwrap(),
        gains: Gains::new(2.0, 0.1),
        l_bar: &[3.0],
        compensator: Compensator {
            a: dcarc::nalgebra::DMatrix::zeros(1, 1),
            b: dcarc::nalgebra::DVector::from_element(1, 1.0),
            c: dcarc::nalgebra::DVector::from_element(1, c_c),
        },
        q_xi: None,
        k_q,
        delta_phi: &[1.0, 1.0],
    };
    let e = design::normal_form(Lin, spec(Some(5.0), 1.0), Dyn(2), Dyn(2)).unwrap_err();
    assert_eq!(e.param(), Some(Param::KQ));
    let e = design::normal_form(Lin, spec(None, f64::NAN), Dyn(2), Dyn(2)).unwrap_err();
    assert_eq!(e.param(), Some(Param::Compensator));
    assert!(e.to_string().starts_with("compensator C_c[0] = NaN"), "{e}");
    // The conditions of a design that holds name their parameters too.
    let r = design::normal_form(Lin, spec(None, 1.0), Dyn(2), Dyn(2))
        .unwrap()
        .report;
    let c34 = r
        .conditions
        .as_slice()
        .iter()
        .find(|c| c.name.starts_with("(34) k_s1"));
    assert_eq!(c34.map(|c| c.param), Some(Param::KS1));
}

#[test]
fn param_names_are_the_code_names() {
    for (p, n) in [
        (Param::KS1, "k_s1"),
        (Param::KSu, "k_su"),
        (Param::D1, "d_1"),
        (Param::EpsilonU, "epsilon_u"),
        (Param::QXi, "q_xi"),
        (Param::KQ, "k_q"),
        (Param::HUGiven, "h_u_given"),
    ] {
        assert_eq!(p.name(), n);
        assert_eq!(p.to_string(), n);
    }
}

/// φ(x) = [1, x_n] again, but with a different δ: a second model of the same
/// structure, for `with_model`.
#[derive(Debug, Clone)]
struct LinScaled(f64);
impl Model<f64> for LinScaled {
    fn num_params(&self) -> usize {
        2
    }
    fn regressor(&self, x: &[f64], phi: &mut [f64]) {
        phi[0] = self.0;
        phi[1] = self.0 * x[x.len() - 1];
    }
    fn delta_bound(&self, _t: f64, _x: &[f64]) -> f64 {
        0.1
    }
}

#[test]
fn with_model_keeps_the_design_and_swaps_only_the_regressor() {
    let c: FirstOrderController<f64, Lin, 2> = design::first_order(Lin, first_spec(None))
        .unwrap()
        .controller;
    // The same regressor under another type: bit for bit the same steps.
    let same = c.clone().with_model(LinScaled(1.0)).unwrap();
    // φ doubled: the model term α_f = ẏ_d − φᵀθ̂ changes by exactly −φᵀθ̂.
    let doubled = c.clone().with_model(LinScaled(2.0)).unwrap();
    assert_eq!(same.gains().k, c.gains().k);
    let s0 = c.initial_state(&[0.5, -1.0], &[0.5], &[0.2]).unwrap();
    let input = StepInput {
        t: 0.0,
        x: &[0.5],
        y_d: &[0.2, 1.0],
        phi_d: None,
    };
    let (mut a, mut b, mut d) = (c.new_output(), same.new_output(), doubled.new_output());
    let (mut sa, mut sb, mut sd) = (s0.clone(), s0.clone(), s0.clone());
    let ua = c.step(&mut sa, &input, 1e-2, &mut a);
    let ub = same.step(&mut sb, &input, 1e-2, &mut b);
    doubled.step(&mut sd, &input, 1e-2, &mut d);
    assert_eq!(ua.to_bits(), ub.to_bits());
    assert_eq!(sa.theta_hat, sb.theta_hat);
    // DCARC: φ_d = φ(y_d) = [1, 0.2]; θ̂(0) = [0.5, −1]: φ_dᵀθ̂ = 0.3, doubled 0.6.
    assert!((a.alpha_f - (1.0 - 0.3)).abs() < 1e-15, "{}", a.alpha_f);
    assert!((d.alpha_f - (1.0 - 0.6)).abs() < 1e-15, "{}", d.alpha_f);
    // A model with another number of parameters is refused, naming the lengths.
    #[derive(Debug)]
    struct Three;
    impl Model<f64> for Three {
        fn num_params(&self) -> usize {
            3
        }
        fn regressor(&self, _x: &[f64], phi: &mut [f64]) {
            phi.fill(1.0);
        }
    }
    let d2: DController<f64, Lin> = c.into_dyn();
    match d2.with_model(Three) {
        Err(DesignError::Dimension {
            expected, found, ..
        }) => assert_eq!((expected, found), (2, 3)),
        other => panic!("expected a dimension refusal, got {other:?}"),
    }
}
