"""The MuJoCo example: robots/planar2.xml is the arm of robots/planar2.urdf, the example's
sensors are dcarc's, and MuJoCo driven by dcarc's DCARC tracks like dcarc's own simulation
(python/examples/mujoco_planar2.py; the numbers are in python/README.md)."""

import importlib.util
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import dcarc

if sys.version_info < (3, 11):
    # mujoco 4 wheels and tomllib need Python >= 3.11; the package itself supports 3.10.
    pytest.skip("the MuJoCo example needs Python >= 3.11", allow_module_level=True)

import mujoco  # noqa: E402  (python/tests/requirements.txt; a missing install is a failure)

from support import ROOT, cli_binary  # noqa: E402
URDF = ROOT / "robots" / "planar2.urdf"
MJCF = ROOT / "robots" / "planar2.xml"
TOL = 1e-9


def load_example():
    spec = importlib.util.spec_from_file_location("mujoco_planar2", ROOT / "python" / "examples" / "mujoco_planar2.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


ex = load_example()


def rel(a, b):
    """max |a − b| / max |b| (floored at 1e-12), the measure of tests/pinocchio/crosscheck.py."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))


def fmt(x):
    return ",".join(repr(float(v)) for v in x)


def states(count, seed):
    """(q, q̇, τ) drawn inside the URDF's joint ranges; the first one at rest at q = 0."""
    rng = np.random.default_rng(seed)
    out = [(np.zeros(2), np.zeros(2), np.zeros(2))]
    lim = np.array([2.96705972839036, 2.61799387799359])
    for _ in range(count - 1):
        out.append((rng.uniform(-lim, lim), rng.uniform(-3.0, 3.0, 2), rng.uniform([-120, -30], [120, 30])))
    return out


def inertia_in_body_frame(model, k):
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[k])
    R = R.reshape(3, 3)
    return R @ np.diag(model.body_inertia[k]) @ R.T


def mujoco_at(model, data, q, dq, tau):
    """MuJoCo's M (mj_fullM), bias C q̇ + G (qfrc_bias), passive forces and q̈ at a state, with
    the example's tanh friction callback."""
    data.qpos[:], data.qvel[:], data.ctrl[:] = q, dq, tau
    with ex.CoulombFriction(model):
        mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    return M, data.qfrc_bias.copy(), data.qfrc_passive.copy(), data.qacc.copy()


# ---------------------------------------------------------------------------
# the MJCF model is the URDF's arm


def test_mjcf_dynamics_equal_dcarcs_urdf_dynamics():
    """M, G, C q̇ + G, the friction F(q̇) and the forward dynamics q̈ of the MJCF in MuJoCo
    against `dcarc robot inspect|forward --json` of the URDF, at 20 random states, to 1e-9
    relative (they agree to ~1e-15: the same arm computed two ways)."""
    exe = cli_binary()
    if exe is None:
        pytest.skip("no dcarc binary in target/ (cargo build --release -p dcarc-cli, or DCARC_CLI=...)")

    def cli(*args):
        p = subprocess.run([str(exe), "robot", *args, "--json"], capture_output=True, text=True, check=True)
        return json.loads(p.stdout)

    model = ex.load_model(str(MJCF))
    data = mujoco.MjData(model)
    worst = {}
    for q, dq, tau in states(20, seed=15):
        M, bias, passive, ddq = mujoco_at(model, data, q, dq, tau)
        _, G, _, _ = mujoco_at(model, data, q, np.zeros(2), np.zeros(2))
        rigid = cli("inspect", str(URDF), "--q=" + fmt(q), "--dq=" + fmt(dq))
        fric = cli("inspect", str(URDF), "--friction", "--q=" + fmt(q), "--dq=" + fmt(dq))
        fwd = cli("forward", str(URDF), "--friction", "--q=" + fmt(q), "--dq=" + fmt(dq), "--tau=" + fmt(tau))
        assert rigid["joints"] == ["shoulder", "elbow"]
        for name, got, want in [
            ("M", M, rigid["M"]),
            ("G", G, rigid["G"]),
            # tau = Y(q, q̇, q̇, 0) θ = C q̇ + G (rigid body), MuJoCo's qfrc_bias.
            ("C dq + G", bias, rigid["tau"]),
            # dcarc's F(q̇) = f_v q̇ + f_c tanh(q̇/v_c); MuJoCo's passive force is −F.
            ("F(dq)", -passive, np.array(fric["tau"]) - np.array(rigid["tau"])),
            ("ddq", ddq, fwd["ddq"]),
        ]:
            worst[name] = max(worst.get(name, 0.0), rel(got, want) if np.abs(want).max() > 0 else np.abs(got).max())
    assert all(v <= TOL for v in worst.values()), worst


def test_mjcf_equals_the_urdf_as_mujoco_itself_reads_it():
    """MuJoCo's own URDF importer on planar2.urdf against planar2.xml: the same body frames,
    masses, centres of mass, inertias, joint axes, damping and gravity, and the URDF's
    Coulomb levels (MuJoCo turns <dynamics friction> into frictionloss) in the MJCF's
    coulomb_f_c; then the same M and C q̇ + G at random states. Needs no dcarc binary."""
    u = mujoco.MjModel.from_xml_path(str(URDF))
    x = ex.load_model(str(MJCF))
    assert (u.nbody, u.nv) == (x.nbody, x.nv) == (3, 2)
    for field in ("body_pos", "body_quat", "body_mass", "body_ipos", "jnt_axis", "dof_damping"):
        assert np.abs(getattr(u, field) - getattr(x, field)).max() <= 1e-12, field
    # The inertia about the centre of mass in the body frame (the importer diagonalises and
    # sorts the principal axes: its body_iquat and body_inertia differ, R diag(I) Rᵀ does not).
    for k in range(1, 3):
        assert np.abs(inertia_in_body_frame(u, k) - inertia_in_body_frame(x, k)).max() <= 1e-12, k
    np.testing.assert_array_equal(u.opt.gravity, x.opt.gravity)
    np.testing.assert_array_equal(u.dof_frictionloss, x.numeric("coulomb_f_c").data)
    # What the MJCF switches off, on purpose (see its comment).
    np.testing.assert_array_equal(x.dof_frictionloss, [0.0, 0.0])
    np.testing.assert_array_equal(x.dof_armature, [0.0, 0.0])
    assert not x.jnt_limited.any() and not (x.geom_contype.any() or x.geom_conaffinity.any())
    assert x.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    du, dx = mujoco.MjData(u), mujoco.MjData(x)
    for q, dq, _ in states(20, seed=3):
        for m, d in ((u, du), (x, dx)):
            d.qpos[:], d.qvel[:] = q, dq
            mujoco.mj_forward(m, d)
        Mu, Mx = np.zeros((2, 2)), np.zeros((2, 2))
        mujoco.mj_fullM(u, du, Mu)
        mujoco.mj_fullM(x, dx, Mx)
        assert rel(Mx, Mu) <= TOL and rel(dx.qfrc_bias, du.qfrc_bias) <= TOL


def test_the_scenarios_true_arm_is_the_mjcf_model(tmp_path):
    """examples/arm/planar2_mujoco.toml's true θ (summary run.theta_true) is planar2.xml's, and
    a scenario whose truth differs is refused by the example (not silently compared)."""
    sc, doc = ex.load(t_end=0.01)
    r = sc.run()
    names = r.summary["design"]["params"]
    got = ex.model_theta(ex.load_model(), names)
    assert rel(got, r.summary["run"]["theta_true"]) <= TOL
    doc["plant"]["theta"]["link2.m"] = 3.3
    doc["plant"]["urdf"] = str(URDF)
    path = tmp_path / "wrong_truth.toml"
    path.write_text(ex.toml_dump(doc))
    with pytest.raises(ValueError, match=r"link2\.m = 3\.3 \(scenario\) vs 3\.0 \(MJCF\)"):
        ex.run(str(path))


@pytest.mark.parametrize("change, message", [
    (lambda p: p.pop("friction"), r"plant\.friction: the MJCF model has the URDF's joint friction"),
    (lambda p: p.update(friction={"v_c": [0.02, 0.01]}), r"plant\.friction\.v_c = \[0\.02, 0\.01\]"),
    (lambda p: p.update(gravity=[0.0, 0.0, -9.8]), r"plant\.gravity = \[0\.0, 0\.0, -9\.8\]"),
    (lambda p: p.update(disturbance=[{"kind": "constant", "value": 0.1}] * 2), r"plant\.disturbance: not reproduced"),
])
def test_a_plant_the_mjcf_is_not_is_refused(change, message):
    sc, doc = ex.load(t_end=0.01)
    r = sc.run()
    change(doc["plant"])
    with pytest.raises(ValueError, match=message):
        ex.check_plant(doc, ex.load_model(), r.summary["design"]["params"], np.array(r.summary["run"]["theta_true"]))


# ---------------------------------------------------------------------------
# the example's sensors are dcarc's


def test_rounding_is_rusts_half_away_from_zero():
    x = np.array([0.5, -0.5, 1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994, 3.2, -3.7])
    np.testing.assert_array_equal(ex.round_half_away(x), [1.0, -1.0, 2.0, 3.0, -3.0, 0.0, -0.0, 3.0, -4.0])


@pytest.mark.parametrize("velocity", ["filter", "difference"])
def test_the_sensors_reproduce_dcarcs_measurements_bit_for_bit(velocity):
    """Fed the true q, q̇ of dcarc's run (logged at every sample), the example's JointSensors
    give exactly dcarc's q_meas, q̇_meas: the same encoder quantisation and velocity estimate."""
    _, doc = ex.load(t_end=1.0)
    doc["sensor"]["velocity"] = velocity
    if velocity != "filter":
        doc["sensor"].pop("velocity_cutoff_hz")
    r = dcarc.Scenario.from_toml(ex.toml_dump(doc), base_dir=str(ROOT / "examples" / "arm")).run()
    sensors = ex.JointSensors(doc["sensor"], 2, doc["simulation"]["sample_period"])
    q_meas = np.column_stack([r["q_meas1"], r["q_meas2"]])
    dq_meas = np.column_stack([r["dq_meas1"], r["dq_meas2"]])
    for k in range(r.n_rows - 1):  # the last row (t_end) is not a sample
        q_m, dq_m = sensors.measure(np.array([r["q1"][k], r["q2"][k]]), np.array([r["dq1"][k], r["dq2"][k]]))
        np.testing.assert_array_equal(q_m, q_meas[k], err_msg="q_meas at row %d" % k)
        np.testing.assert_array_equal(dq_m, dq_meas[k], err_msg="dq_meas at row %d" % k)
    # The quantiser did act: measured and true positions differ, by at most half a count.
    quantum = 2 * math.pi / 131072
    err = np.abs(q_meas[:-1] - np.column_stack([r["q1"], r["q2"]])[:-1])
    assert 0 < err.max() <= quantum / 2 * (1 + 1e-9)


def test_the_friction_callback_is_restored():
    model = ex.load_model()
    before = mujoco.get_mjcb_passive()
    with ex.CoulombFriction(model):
        assert mujoco.get_mjcb_passive() is not None
    assert mujoco.get_mjcb_passive() is before


# ---------------------------------------------------------------------------
# MuJoCo + dcarc.ArmController against scenario.run()


def test_exact_sensing_agrees_to_rounding():
    """With exact q, q̇ both simulators integrate the same ODE with the same RK4 steps and the
    same τ_k: the tracking errors agree to rounding (measured 2.2e-15 rad over 6 s), within
    TOL_EXACT = 1e-9 rad; so do the torques and the estimates."""
    cmp, _, _ = ex.run(t_end=2.0, exact_sensing=True)
    assert cmp["max_norm_e_dcarc"] > 1e-3  # a real tracking error, not a trivial zero
    assert ex.within(cmp, ex.TOL_EXACT), cmp["max_diff_norm_e"]
    assert cmp["max_diff_e"] <= 1e-12 and cmp["max_diff_tau"] <= 1e-9
    assert cmp["max_rel_diff_theta_hat"] <= 1e-12


def test_a_finer_mujoco_step_differs_by_dcarcs_rk4_error_only():
    """MuJoCo's RK4 at T_s/16 against dcarc's at T_s/4: the difference is dcarc's own RK4
    error (measured 3.6e-10 rad over 6 s), still within TOL_EXACT, and no longer rounding."""
    cmp, _, _ = ex.run(t_end=2.0, exact_sensing=True, mujoco_substeps=16)
    assert 1e-13 < cmp["max_diff_norm_e"] <= ex.TOL_EXACT["max"]


def test_exact_sensing_tolerance_sees_any_other_plant():
    """What TOL_EXACT would not let through: MuJoCo's own frictionloss instead of the tanh
    friction, and τ_k applied one MuJoCo step (0.25 ms) late; each is orders of magnitude
    above it (measured over 6 s: 1.3e-4 and 3.4e-5 rad)."""
    for kwargs in ({"friction": "frictionloss"}, {"delay_substeps": 1}):
        cmp, _, _ = ex.run(t_end=2.0, exact_sensing=True, **kwargs)
        assert cmp["max_diff_norm_e"] > 1e3 * ex.TOL_EXACT["max"], kwargs


def test_quantised_sensing_agrees_within_the_stated_tolerance():
    """The scenario as shipped (2^17-count encoders, filtered difference): within
    TOL_QUANTISED (on this machine no reading rounds the other way: d is at rounding)."""
    cmp, _, _ = ex.run(t_end=2.0)
    assert ex.within(cmp, ex.TOL_QUANTISED), (cmp["max_diff_norm_e"], cmp["rms_diff_norm_e"])


def test_quantised_tolerance_holds_when_readings_round_the_other_way():
    """MuJoCo started 1e-9 rad off dcarc's q(0): encoder readings flip (the torques then differ
    by more than 1 N m for a sample), and the difference is the quantised loop's own spread,
    still within TOL_QUANTISED (measured at 2 s: 9.3e-5 rad max, 1.8e-5 rad RMS)."""
    cmp, _, _ = ex.run(t_end=2.0, perturb_q0=1e-9)
    assert cmp["max_diff_tau"] > 1.0
    assert ex.within(cmp, ex.TOL_QUANTISED), (cmp["max_diff_norm_e"], cmp["rms_diff_norm_e"])


def test_quantised_tolerance_sees_a_missing_quantiser():
    """MuJoCo with exact sensing against dcarc with its encoders fails TOL_QUANTISED (measured
    at 2 s: 2.0e-3 rad max, 8.3e-4 rad RMS): the tolerance is tighter than the sensor's effect."""
    sc, doc = ex.load(t_end=2.0)
    r = sc.run()
    dc = ex.dcarc_log(r, 2, r.summary["design"]["params"])
    exact = dict(doc)
    exact.pop("sensor")
    mj = ex.simulate_mujoco(ex.load_model(), sc.controller(), sc.reference, exact)
    cmp = ex.compare(mj, dc)
    assert cmp["rms_diff_norm_e"] > 3 * ex.TOL_QUANTISED["rms"]
    assert not ex.within(cmp, ex.TOL_QUANTISED)


def test_the_euler_residual_is_first_order_in_the_step():
    """MuJoCo's default semi-implicit Euler against dcarc's RK4: the difference is Euler's
    error, O(h) — a 4 times smaller MuJoCo step gives a 4 times smaller difference."""
    coarse, _, _ = ex.run(t_end=2.0, exact_sensing=True, integrator="euler")
    fine, _, _ = ex.run(t_end=2.0, exact_sensing=True, integrator="euler", mujoco_substeps=16)
    ratio = coarse["max_diff_e"] / fine["max_diff_e"]
    assert coarse["max_diff_e"] > 1e-6
    assert 3.5 < ratio < 4.5, ratio


def test_the_example_runs_from_the_command_line(tmp_path):
    args = ["--t-end", "0.5", "--out", str(tmp_path)]
    if importlib.util.find_spec("matplotlib") is not None:
        args.append("--plot")
    p = subprocess.run([sys.executable, str(ROOT / "python" / "examples" / "mujoco_planar2.py"), *args],
                       capture_output=True, text=True, cwd=str(ROOT))
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.count("within the tolerance: yes") == 2, p.stdout
    for mode in ("scenario", "exact"):
        table = np.loadtxt(tmp_path / ("mujoco_planar2_%s.csv" % mode), delimiter=",", skiprows=1)
        assert table.shape == (501, 11)
    if "--plot" in args:
        assert (tmp_path / "mujoco_planar2.png").stat().st_size > 0


def test_the_example_fails_when_outside_the_tolerance(tmp_path, monkeypatch):
    """Exit status 1 when a comparison misses its tolerance (here a tolerance made impossible)."""
    monkeypatch.setitem(ex.TOL_EXACT, "max", 0.0)
    assert ex.main(["--t-end", "0.2", "--sensing", "exact", "--out", str(tmp_path)]) == 1
