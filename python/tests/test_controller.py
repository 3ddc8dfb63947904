"""dcarc.Controller and dcarc.ArmController: the core's step in a Python loop.

The strongest check is the simulator itself: its sampled loop logs, at every
sample t_k, the measurement the law read and the input it applied; a
controller from ``scenario.controller()`` fed the same measurements and
``scenario.reference(t_k)`` must return the same inputs bit for bit (it is
the same function on the same numbers), and its θ̂ must follow the logged
θ̂. Then: keyword construction equals the scenario's, a Python regressor
equals the catalogue, and every error path.
"""

import math
import pathlib
import re

import numpy as np
import pytest

import dcarc

ROOT = pathlib.Path(__file__).resolve().parents[2]
EX = ROOT / "examples"


def every_sample(path, t_end):
    """The scenario at ``path`` logging every sample, shortened to t_end."""
    text = path.read_text()
    m = re.search(r"sample_period\s*=\s*([0-9.eE+-]+)", text)
    ts = float(m.group(1))
    text = re.sub(r"(?m)^t_end\s*=.*$", f"t_end = {t_end}", text)
    text = re.sub(r"(?m)^output_interval\s*=.*\n", "", text)
    text = re.sub(r"(?m)^\[simulation\]\n", f"[simulation]\noutput_interval = {ts!r}\n", text)
    return dcarc.Scenario.from_toml(text, base_dir=path.parent), ts


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


# --------------------------------------------------------------------------
# single-input
# --------------------------------------------------------------------------


def test_step_equals_the_simulators_sampled_loop_bit_for_bit():
    # Noise, quantisation: the measurement differs from the truth, and the
    # controller only sees the logged measurement.
    sc, ts = every_sample(EX / "first_order_dcarc_sampled.toml", 0.5)
    r = sc.run()
    ctrl = sc.controller()
    assert ctrl.sample_period == ts
    p = ctrl.num_params
    n_rows = r.n_rows
    assert n_rows == 501
    u = np.empty(n_rows)
    th = np.empty((n_rows, p))
    for k in range(n_rows):
        t = r["t"][k]
        assert t == k * ts  # the loop's t_k
        th[k] = ctrl.theta_hat  # before the step, as the row logs it
        u[k] = ctrl.step(t, r["x1_meas"][k], sc.reference(t))
        assert ctrl.terms["status"] in ("ok", "saturated")
    assert np.array_equal(bits(u), bits(r["u"]))
    for i in range(p):
        assert np.array_equal(bits(th[:, i]), bits(r[f"theta_hat{i + 1}"]))
    # The terms are the ones the run logged (last row).
    t = ctrl.terms
    assert t["u"] == u[-1]
    assert t["alpha_f"] == r["u_f"][-1] and t["alpha_s2"] == r["u_s2"][-1]
    assert t["k_s1"] == r["k_s1"][-1] and t["h"] == r["h"][-1]
    # θ̂ actually moved (the check above is not vacuous).
    assert np.max(np.abs(th[-1] - th[0])) > 1e-3


def test_third_order_controller_with_compensator_steps_like_the_loop():
    # Normal form n = 3 (examples/third_order_dcarc.toml is continuous):
    # made sampled here, the step still matches the loop bit for bit.
    text = (EX / "third_order_dcarc.toml").read_text()
    text = re.sub(r"(?ms)^\[simulation\].*", "", text)
    text += '\n[simulation]\nmode = "sampled"\nsample_period = 0.0005\nt_end = 0.2\noutput_interval = 0.0005\n'
    sc = dcarc.Scenario.from_toml(text)
    r = sc.run()
    ctrl = sc.controller()
    assert ctrl.order == 3
    u = [
        ctrl.step(r["t"][k], [r[f"x{j}_meas"][k] for j in (1, 2, 3)], sc.reference(r["t"][k]))
        for k in range(r.n_rows)
    ]
    assert np.array_equal(bits(u), bits(r["u"]))
    assert ctrl.terms["e"].shape == (3,)


def first_order_kwargs():
    """The controller of examples/first_order_dcarc_sampled.toml, as keyword arguments."""
    return dict(
        law="dcarc",
        order=1,
        regressor=[
            {"kind": "constant"},
            {"kind": "sin", "omega": 2.0},
            {"kind": "tanh", "c": 0.05},
            {"kind": "signed_square"},
        ],
        theta_min=np.array([-1.0, 0.0, -2.0, -1.0]),
        theta_max=[1.0, 2.0, 0.0, 0.5],
    )


def test_keyword_construction_equals_the_scenario_controller():
    sc = dcarc.load_scenario(EX / "first_order_dcarc_sampled.toml")
    text = (EX / "first_order_dcarc_sampled.toml").read_text()
    import tomllib

    doc = tomllib.loads(text)
    kw = first_order_kwargs()
    kw.update(doc["controller"])
    # The file leaves delta to its default, the bound of its disturbance (0.2).
    assert "delta" not in doc["plant"]
    kw["delta"] = doc["plant"]["disturbance"]["amplitude"]
    kw["x0"] = doc["plant"]["x0"]
    kw["reference"] = doc["reference"]
    kw["sample_period"] = doc["simulation"]["sample_period"]
    a, b = sc.controller(), dcarc.Controller(**kw)
    assert (b.law, b.order, b.num_params, b.sample_period) == ("dcarc", 1, 4, a.sample_period)
    assert np.array_equal(a.theta_hat, b.theta_hat)
    assert a.k_s1 == b.k_s1
    for k in range(300):
        t = k * 1e-3
        x = 0.3 * math.cos(3 * t)
        yd = sc.reference(t)
        assert a.step(t, x, yd) == b.step(t, x, yd)
    assert np.array_equal(a.theta_hat, b.theta_hat)


def test_python_regressor_equals_the_catalogue_bit_for_bit():
    # constant and x|x|: numpy computes them with the same IEEE operations.
    base = dict(
        law="dcarc",
        theta_min=[-1.0, -1.0],
        theta_max=[1.0, 0.5],
        k=5.0,
        epsilon=0.01,
        gamma=[50.0, 50.0],
        delta=0.1,
        sample_period=1e-3,
    )
    cat = dcarc.Controller(regressor=[{"kind": "constant"}, {"kind": "signed_square"}], **base)
    calls = []

    def phi(x):
        calls.append(x.copy())
        return np.array([1.0, x[0] * abs(x[0])])

    py = dcarc.Controller(regressor=phi, **base)
    assert "Python callable" in repr(py)
    for law in ("dcarc", "arc"):
        for c in (cat, py):
            c.reset()
        for k in range(200):
            t = k * 1e-3
            yd = [math.sin(t), math.cos(t)]
            x = 0.2 + 0.5 * math.sin(5 * t)
            assert cat.step(t, x, yd) == py.step(t, x, yd)
        assert np.array_equal(cat.theta_hat, py.theta_hat)
        assert calls, "the callback was called"
        base["law"] = "arc"
        cat = dcarc.Controller(regressor=[{"kind": "constant"}, {"kind": "signed_square"}], **base)
        py = dcarc.Controller(regressor=phi, **base)


def test_a_failing_python_regressor_raises_after_a_fault_and_keeps_the_state():
    state = {"fail": False}

    def phi(x):
        if state["fail"]:
            raise RuntimeError("sensor model broke")
        return [1.0]

    c = dcarc.Controller(
        law="dcarc", regressor=phi, theta_min=[-1.0], theta_max=[1.0], k=1.0, epsilon=0.1,
        gamma=[10.0], sample_period=1e-2,
    )
    c.step(0.0, 0.5, [0.0, 0.0])
    th = c.theta_hat
    state["fail"] = True
    with pytest.raises(RuntimeError, match="sensor model broke"):
        c.step(0.01, 0.5, [0.0, 0.0])
    assert c.faults == 1
    assert np.array_equal(c.theta_hat, th)
    assert c.terms["status"].startswith("fault")
    state["fail"] = False
    c.step(0.02, 0.5, [0.0, 0.0])
    assert c.faults == 1 and not np.array_equal(c.theta_hat, th)

    wrong = dcarc.Controller(
        law="arc", regressor=lambda x: [1.0, 2.0], theta_min=[-1.0], theta_max=[1.0], k=1.0,
        epsilon=0.1, gamma=[1.0], sample_period=1e-2,
    )
    with pytest.raises(ValueError, match=r"expected 1 entries"):
        wrong.step(0.0, 0.5, [0.0, 0.0])


def test_non_finite_measurements_fault_instead_of_corrupting_the_state():
    c = dcarc.load_scenario(EX / "first_order_dcarc_sampled.toml").controller()
    c.step(0.0, 0.3, [0.2, 1.0])
    th = c.theta_hat
    for bad in (math.nan, math.inf, -math.inf):
        u = c.step(0.001, bad, [0.2, 1.0])
        assert math.isfinite(u)
        assert c.terms["status"] == "fault: non-finite measurement"
    u = c.step(0.001, 0.3, [math.nan, 1.0])
    assert c.terms["status"] == "fault: non-finite reference"
    assert c.faults == 4
    assert np.array_equal(c.theta_hat, th)


def test_evaluate_leaves_the_state_and_takes_a_given_theta_hat():
    c = dcarc.load_scenario(EX / "first_order_dcarc_sampled.toml").controller()
    th0 = c.theta_hat
    u1 = c.evaluate(0.0, 0.4, [0.2, 1.0])
    assert np.array_equal(c.theta_hat, th0)
    rate = c.terms["theta_hat_dot"]
    assert rate.shape == (4,)
    other = np.array([0.5, 1.5, -0.5, 0.0])
    u2 = c.evaluate(0.0, 0.4, [0.2, 1.0], theta_hat=other)
    assert np.array_equal(c.theta_hat, th0)
    c.reset(theta_hat0=other)
    assert u2 == c.evaluate(0.0, 0.4, [0.2, 1.0]) and u1 != u2
    # α_f = ẏ_d − φ_dᵀθ̂ (DCARC, eq. (11)) by hand.
    phi_d = c.terms["phi"]
    assert phi_d[0] == 1.0 and phi_d[1] == pytest.approx(math.sin(0.4))
    assert c.terms["alpha_f"] == pytest.approx(1.0 - phi_d @ other, abs=1e-15)


def test_bad_arguments_name_the_argument():
    c = dcarc.load_scenario(EX / "first_order_dcarc_sampled.toml").controller()
    with pytest.raises(ValueError, match=r"^x: expected 1 entries"):
        c.step(0.0, [0.1, 0.2], [0.0, 0.0])
    with pytest.raises(ValueError, match=r"^y_d: expected 2 entries"):
        c.step(0.0, 0.1, [0.0])
    with pytest.raises(TypeError, match=r"^x: expected a float"):
        c.step(0.0, "0.1", [0.0, 0.0])
    with pytest.raises(ValueError, match=r"^dt: must be finite and > 0"):
        c.step(0.0, 0.1, [0.0, 0.0], dt=-1.0)
    with pytest.raises(ValueError, match=r"^theta_hat0: expected 4 entries"):
        c.reset(theta_hat0=[1.0])
    cont = dcarc.load_scenario(EX / "first_order_dcarc.toml").controller()
    assert cont.sample_period is None
    with pytest.raises(ValueError, match="no sample_period"):
        cont.step(0.0, 0.1, [0.0, 0.0])
    assert math.isfinite(cont.step(0.0, 0.1, [0.0, 0.0], dt=1e-3))

    kw = first_order_kwargs()
    with pytest.raises(dcarc.ScenarioError) as e:
        dcarc.Controller(k=-1.0, epsilon=0.01, gamma=[1.0] * 4, **kw)
    assert e.value.argument == "k" and e.value.key_path == "controller.k"
    assert str(e.value).startswith("Controller(): argument k: controller.k = -1")
    assert e.value.snippet is None  # no line of a document the caller never saw
    with pytest.raises(dcarc.ScenarioError) as e:
        dcarc.Controller(kk=1.0, **kw)
    assert e.value.argument == "kk" and "did you mean `k`" in str(e.value)
    kw["theta_max"] = [1.0, 2.0, 0.0, -2.0]  # below theta_min[3]
    with pytest.raises(dcarc.ScenarioError) as e:
        dcarc.Controller(k=1.0, epsilon=0.01, gamma=[1.0] * 4, **kw)
    assert e.value.argument.startswith("theta_m")
    with pytest.raises(TypeError, match="accepted only for regressor"):
        dcarc.Controller(k=lambda: 1.0, **first_order_kwargs())
    with pytest.raises(ValueError, match="catalogue"):
        dcarc.Controller(
            law="dcarc", regressor=lambda x: [1.0], theta_min=[-1.0], theta_max=[1.0],
            k=1.0, epsilon=0.1, gamma=[1.0], delta_phi="catalogue",
        )
    with pytest.raises(TypeError, match="cannot use a value of type object"):
        dcarc.Controller(k=object(), **first_order_kwargs())


def test_laws_without_a_step_here_are_refused_by_name():
    text = (EX / "first_order_dcarc.toml").read_text()
    text = re.sub(r"(?ms)^\[controller\].*?(?=^\[simulation\])", '[controller]\nlaw = "pid"\npid = { omega = 30.0 }\n\n', text)
    sc = dcarc.Scenario.from_toml(text)
    with pytest.raises(ValueError, match='law = "pid" has no step'):
        sc.controller()


# --------------------------------------------------------------------------
# manipulators
# --------------------------------------------------------------------------


def test_arm_step_equals_the_simulators_sampled_loop_bit_for_bit():
    # 2^17-count encoders, filtered differenced velocity, torque limits, a Y_d
    # table in the simulator (the controller computes Y_d on-line: the same
    # function on the same numbers), and the payload picked up at 3 s (inside the 3.2 s run).
    sc, ts = every_sample(EX / "arm" / "planar2_dcarc_sampled.toml", 3.2)
    r = sc.run()
    arm = sc.controller()
    n, p = arm.joints, arm.num_params
    assert (n, p) == (2, len(arm.param_names)) and arm.sample_period == ts
    taus = np.empty((r.n_rows, n))
    th = np.empty((r.n_rows, p))
    for k in range(r.n_rows):
        t = r["t"][k]
        q = [r[f"q_meas{i + 1}"][k] for i in range(n)]
        dq = [r[f"dq_meas{i + 1}"][k] for i in range(n)]
        th[k] = arm.theta_hat
        taus[k] = arm.step(t, q, dq, *sc.reference(t))
    for i in range(n):
        assert np.array_equal(bits(taus[:, i]), bits(r[f"tau{i + 1}"])), i
    for j, name in enumerate(arm.param_names):
        assert np.array_equal(bits(th[:, j]), bits(r[f"theta_hat[{name}]"])), name
    terms = arm.terms
    assert np.array_equal(terms["tau_model"], [r["tau_model1"][-1], r["tau_model2"][-1]])
    assert np.allclose(terms["tau_law"], terms["tau_model"] + terms["tau_ks"] + terms["tau_kn"]
                       + terms["tau_s2"] + terms["tau_pd"] + terms["tau_dcal"], rtol=1e-12, atol=1e-12)


def test_arm_keyword_construction_equals_the_scenario_controller():
    import tomllib

    path = EX / "arm" / "planar2_dcarc.toml"
    sc = dcarc.load_scenario(path)
    doc = tomllib.loads(path.read_text())
    kw = dict(doc["plant"])
    kw.pop("kind")
    kw["urdf"] = str((path.parent / kw["urdf"]).resolve())
    kw.update(doc["controller"])
    kw["lambda_"] = kw.pop("lambda")
    kw["reference"] = doc["reference"]
    a = sc.controller()
    # zeta = "estimate" samples the reference over [0, t_end]: the same horizon.
    b = dcarc.ArmController(**kw, sample_period=1e-3, t_end=doc["simulation"]["t_end"])
    assert b.law == a.law and b.param_names == a.param_names
    assert np.array_equal(a.theta_hat, b.theta_hat)
    q, dq = np.array([0.1, -0.2]), np.array([0.3, 0.1])
    for k in range(50):
        t = k * 1e-3
        ref = sc.reference(t)
        assert np.array_equal(a.step(t, q, dq, *ref, dt=1e-3), b.step(t, q, dq, *ref))
    assert np.array_equal(a.theta_hat, b.theta_hat)
    # A tabulated Y_d (what a table stores) gives the same torque as on-line.
    a.reset(), b.reset()
    q_d, dq_d, ddq_d = sc.reference(0.5)
    y = b.desired_regressor(q_d, dq_d, ddq_d)
    assert y.shape == (2, a.num_params)
    # Y_d θ̂ is the model term of DCARC (R7): τ_model = Y_d θ̂.
    tau_online = b.step(0.5, q, dq, q_d, dq_d, ddq_d)
    assert np.allclose(b.terms["tau_model"], y @ a.theta_hat, rtol=1e-12)
    assert np.array_equal(a.step(0.5, q, dq, q_d, dq_d, ddq_d, y_d=y, dt=1e-3), tau_online)
    with pytest.raises(ValueError, match=r"^y_d: expected"):
        a.step(0.5, q, dq, q_d, dq_d, ddq_d, y_d=y[:, :3], dt=1e-3)


def test_arm_errors_name_the_argument():
    with pytest.raises(dcarc.ScenarioError) as e:
        dcarc.ArmController(urdf=str(ROOT / "robots/planar2.urdf"), box_relative=0.3, law="dcarc",
                            lambda_=-5.0, k_s=[60.0, 20.0], gamma=2.0, epsilon=[1.0, 0.5],
                            zeta="estimate")
    assert e.value.argument.startswith("lambda_"), e.value.argument
    with pytest.raises(dcarc.ScenarioError) as e:
        dcarc.ArmController(urdf="no/such.urdf", box_relative=0.3, law="pd")
    assert e.value.argument == "urdf"
    arm = dcarc.load_scenario(EX / "arm" / "planar2_dcarc_sampled.toml").controller()
    z = np.zeros(2)
    with pytest.raises(ValueError, match=r"^dq: expected 2 entries"):
        arm.step(0.0, z, np.zeros(3), z, z, z)
    tau = arm.step(0.0, [math.nan, 0.0], z, z, z, z)
    assert arm.terms["status"].startswith("fault") and arm.faults == 1
    assert np.all(np.isfinite(tau))
