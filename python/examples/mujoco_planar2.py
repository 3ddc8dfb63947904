"""DCARC from dcarc driving the planar2 arm in MuJoCo, against dcarc's own simulation.

The arm is robots/planar2.xml, the MJCF model of robots/planar2.urdf (same masses, centres
of mass, inertias, frames, joint axes, gravity; viscous damping f_v; no contacts, no
armature). The scenario is examples/arm/planar2_mujoco.toml: DCARC (R7) sampled at 1 kHz,
2^17-count encoders, velocity by a filtered encoder difference. This script

1. loads the scenario with ``dcarc.load_scenario`` and builds its controller with
   ``scenario.controller()`` (a ``dcarc.ArmController``: the core's ``step``, the function
   dcarc's sampled loop and firmware call);
2. simulates the MJCF model in MuJoCo with that controller in the loop: at every sample
   ``t_k = k T_s`` it reads MuJoCo's joint state, measures it like dcarc's sensors
   (encoder quantisation and the filtered difference, in numpy, exactly the arithmetic of
   crates/dcarc-sim/src/arm/sensor.rs), calls ``arm.step`` with ``scenario.reference(t_k)``,
   and holds τ_k over ``substeps`` MuJoCo steps (zero-order hold); the Coulomb friction
   ``f_c tanh(q̇/v_c)`` of dcarc's plant model, for which MuJoCo has no element, is added
   to ``qfrc_passive`` by a ``mjcb_passive`` callback (evaluated at every integrator stage);
3. runs dcarc's own simulation of the same scenario (``scenario.run()``);
4. compares the two tracking errors e(t) = q(t) − q_d(t) at every sample and prints the
   largest and RMS difference of ‖e‖ (and of e itself, of τ and of θ̂) with the tolerance;
5. does it again with exact sensing, where the two must agree to rounding.

Usage (from the repository root, with the package and mujoco installed)::

    python python/examples/mujoco_planar2.py [--t-end 6] [--plot] [--out DIR]
        [--sensing both|scenario|exact] [--integrator rk4|euler|implicitfast|implicit]
        [--friction tanh|frictionloss] [--mujoco-substeps N] [--delay-substeps N]
        [--perturb-q0 RAD]

By default it compares twice: with the scenario's sensors (tolerance TOL_QUANTISED) and with
exact sensing (the [sensor] table removed on both sides, tolerance TOL_EXACT). Exit status 0
when both are within their tolerances, 1 otherwise; the tolerances are checked for the
default MuJoCo settings only (RK4 at dcarc's step, the tanh friction, no delay, no
perturbation): the other flags are the measurements python/README.md reports.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tomllib

import numpy as np

import dcarc

try:
    import mujoco
except ImportError as err:  # pragma: no cover - the message is the point
    raise SystemExit("this example needs MuJoCo: pip install -r python/tests/requirements.txt (%s)" % err)

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
SCENARIO = os.path.join(ROOT, "examples", "arm", "planar2_mujoco.toml")
MODEL = os.path.join(ROOT, "robots", "planar2.xml")

#: Tolerances on d(t) = |‖e_MuJoCo(t)‖ − ‖e_dcarc(t)‖| (rad), by sensing (python/README.md has the
#: measurements behind them).
#: exact sensing: the same ODE, the same RK4 steps, the same τ_k, so rounding only (measured
#: 2.2e-15 rad over the 6 s); 1e-9 also covers MuJoCo at a finer step than dcarc's (then d is
#: dcarc's own RK4 error, measured 3.6e-10 rad) and nothing else: a different integrator,
#: friction model or a sampling-phase shift is 1e-5 … 1e-4 rad.
TOL_EXACT = {"max": 1e-9}
#: the scenario's 2^17-count encoders: as long as no encoder reading rounds the other way the
#: two loops see the same counts and d stays at rounding (measured 3.5e-12 rad); but a plant
#: difference of 1e-12 rad mostly, of 1e-10 rad always flips a reading somewhere in the 6 s,
#: the quantised loop (filtered difference, high-gain robust term) answers with a torque up
#: to 38 N m different for one sample, and d grows to the quantised loop's own spread: over 54
#: starts perturbed by 1e-12 … 1e-6 rad at most 4.1e-4 rad (max) and 3.9e-5 rad (RMS). The
#: tolerance is 2.5 times that, and below what the sensor model itself does to e (2.1e-3 rad
#: max, 1.0e-3 rad RMS between dcarc with and without [sensor]), so a MuJoCo loop without the
#: Python quantiser fails it.
TOL_QUANTISED = {"max": 1e-3, "rms": 1e-4}


def tolerance(exact_sensing):
    return TOL_EXACT if exact_sensing else TOL_QUANTISED


def within(cmp, tol):
    """Whether a comparison is within a tolerance (max and, if given, RMS of d(t))."""
    return cmp["max_diff_norm_e"] <= tol["max"] and cmp["rms_diff_norm_e"] <= tol.get("rms", math.inf)


INTEGRATORS = {
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}


# ---------------------------------------------------------------------------
# the scenario: the file, optionally with a few keys changed


def toml_value(v):
    """A TOML literal for the values a scenario file holds (scalars, arrays, inline tables)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if v != v else ("inf" if v > 0 else "-inf")
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join("%s = %s" % (json.dumps(k), toml_value(x)) for k, x in v.items()) + " }"
    raise TypeError("no TOML literal for %r" % (v,))


def toml_dump(doc):
    """A scenario dict (as tomllib reads it) back to TOML text: top-level scalars, then one
    [table] per top-level table, nested tables written inline."""
    lines = ["%s = %s" % (json.dumps(k), toml_value(v)) for k, v in doc.items() if not isinstance(v, dict)]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append("")
            lines.append("[%s]" % k)
            lines.extend("%s = %s" % (json.dumps(kk), toml_value(vv)) for kk, vv in v.items())
    return "\n".join(lines) + "\n"


def load(path=SCENARIO, t_end=None, exact_sensing=False):
    """The scenario and its parsed TOML: the file as it is (``dcarc.load_scenario``), or with
    ``[simulation] t_end`` replaced and/or the ``[sensor]`` table removed (exact q, q̇)."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    if t_end is None and not exact_sensing:
        return dcarc.load_scenario(path), doc
    if t_end is not None:
        doc["simulation"]["t_end"] = float(t_end)
    if exact_sensing:
        doc.pop("sensor", None)
    return dcarc.Scenario.from_toml(toml_dump(doc), base_dir=os.path.dirname(os.path.abspath(path))), doc


# ---------------------------------------------------------------------------
# dcarc's sensors, in numpy


def round_half_away(x):
    """Rust's f64::round (halves away from zero), exactly: numpy's round goes to even, and
    floor(x + 0.5) is wrong for 0.49999999999999994."""
    r = np.trunc(x)
    return r + np.where(np.abs(x - r) >= 0.5, np.sign(x), 0.0)


class JointSensors:
    """crates/dcarc-sim/src/arm/sensor.rs's JointSensors::measure without noise:

        q_m,k = Q(q(t_k)),  Q(x) = round(x / Δq) Δq,  Δq = 2π / counts
        exact:      q̇_m,k = q̇(t_k)
        difference: q̇_m,k = (q_m,k − q_m,k−1) / T_s
        filter:     v_k = a v_{k−1} + (1 − a)(q_m,k − q_m,k−1) / T_s,  a = exp(−2π f_c T_s)

    with the true q̇(0) at k = 0 for the difference and the filter. Same operations in the
    same order as the Rust code, so the same bits."""

    def __init__(self, sensor, n, ts):
        counts = sensor.get("encoder_counts", 0)
        counts = [float(counts)] * n if not isinstance(counts, list) else [float(c) for c in counts]
        # ArmSensor::quantum_of for revolute joints (planar2 has only those).
        self.quantum = np.array([0.0 if c == 0.0 else 2.0 * math.pi / c for c in counts])
        self.velocity = sensor.get("velocity", "exact")
        if self.velocity not in ("exact", "difference", "filter"):
            raise ValueError("sensor.velocity = %r: this example knows exact, difference, filter" % self.velocity)
        for key in ("noise_std_q", "noise_std_dq"):
            if any(x != 0 for x in sensor.get(key, [0.0])):
                raise ValueError("sensor.%s: dcarc's noise streams are not reproduced here; remove it" % key)
        self.alpha = math.exp(-2.0 * math.pi * sensor["velocity_cutoff_hz"] * ts) if self.velocity == "filter" else 0.0
        self.ts = ts
        self.prev = np.zeros(n)
        self.filt = np.zeros(n)
        self.started = False

    def measure(self, q, dq):
        quantised = self.quantum > 0.0
        safe = np.where(quantised, self.quantum, 1.0)
        q_m = np.where(quantised, round_half_away(q / safe) * safe, q)
        if self.velocity == "exact" or not self.started:
            dq_m = dq.copy()
            if self.velocity == "filter":
                self.filt = dq.copy()
        elif self.velocity == "difference":
            dq_m = (q_m - self.prev) / self.ts
        else:
            d = (q_m - self.prev) / self.ts
            self.filt = self.alpha * self.filt + (1.0 - self.alpha) * d
            dq_m = self.filt.copy()
        self.prev = q_m
        self.started = True
        return q_m, dq_m


# ---------------------------------------------------------------------------
# the MuJoCo side


class CoulombFriction:
    """Adds −f_c tanh(q̇/v_c) to qfrc_passive at every evaluation of the dynamics (every stage
    of every integrator step) through MuJoCo's global mjcb_passive callback; f_c, v_c from the
    model's custom numerics coulomb_f_c, coulomb_v_c. A context manager: the previous callback
    is restored on exit. ``mode = "frictionloss"`` instead sets MuJoCo's own (constraint-based,
    dry) Coulomb model dof_frictionloss = f_c, for the measurement of what that changes."""

    def __init__(self, model, mode="tanh"):
        self.model = model
        self.f_c = np.array(model.numeric("coulomb_f_c").data)
        self.v_c = np.array(model.numeric("coulomb_v_c").data)
        if mode not in ("tanh", "frictionloss"):
            raise ValueError("friction mode %r: tanh or frictionloss" % mode)
        self.mode = mode
        self.previous = None

    def _passive(self, m, d):
        d.qfrc_passive[:] -= self.f_c * np.tanh(d.qvel / self.v_c)

    def __enter__(self):
        self.previous = mujoco.get_mjcb_passive()
        if self.mode == "tanh":
            self.model.dof_frictionloss[:] = 0.0
            mujoco.set_mjcb_passive(self._passive)
        else:
            self.model.dof_frictionloss[:] = self.f_c
            mujoco.set_mjcb_passive(None)
        return self

    def __exit__(self, *exc):
        mujoco.set_mjcb_passive(self.previous)
        self.model.dof_frictionloss[:] = 0.0
        return False


def load_model(path=MODEL):
    return mujoco.MjModel.from_xml_path(path)


def model_theta(model, names):
    """The MJCF model's parameters under dcarc's names (``linkK.m``, ``linkK.mc_x``, …, about
    the link frame's origin, ``jointK.f_v``, ``jointK.f_c``), for checking that a scenario's
    true θ is this model."""
    out = {}
    for k in range(1, model.nbody):
        m = model.body_mass[k]
        c = model.body_ipos[k]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, model.body_iquat[k])
        R = R.reshape(3, 3)
        Ic = R @ np.diag(model.body_inertia[k]) @ R.T
        I = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        link = "link%d" % k
        out.update({link + ".m": m, link + ".mc_x": m * c[0], link + ".mc_y": m * c[1], link + ".mc_z": m * c[2],
                    link + ".I_xx": I[0, 0], link + ".I_xy": I[0, 1], link + ".I_yy": I[1, 1],
                    link + ".I_xz": I[0, 2], link + ".I_yz": I[1, 2], link + ".I_zz": I[2, 2]})
    f_c = model.numeric("coulomb_f_c").data
    for i in range(model.nv):
        out["joint%d.f_v" % (i + 1)] = model.dof_damping[i]
        out["joint%d.f_c" % (i + 1)] = f_c[i]
    return np.array([out.get(n, np.nan) for n in names])


def check_plant(doc, model, names, theta_true):
    """ValueError unless the scenario's true plant is the MJCF model: the same θ (inertial
    parameters, f_v, f_c), v_c and gravity, and nothing MuJoCo's side does not reproduce."""
    plant = doc.get("plant", {})
    for key in ("disturbance", "payload", "rotor_inertia", "randomize"):
        if key in plant:
            raise ValueError("plant.%s: not reproduced in MuJoCo by this example; remove it" % key)
    if "friction" not in plant:
        raise ValueError("plant.friction: the MJCF model has the URDF's joint friction; the scenario needs [plant.friction]")
    v_c = plant["friction"].get("v_c", [0.01] * model.nv)
    if list(map(float, v_c)) != list(model.numeric("coulomb_v_c").data):
        raise ValueError("plant.friction.v_c = %r: the MJCF's coulomb_v_c is %r" % (v_c, list(model.numeric("coulomb_v_c").data)))
    gravity = [float(g) for g in plant.get("gravity", [0.0, 0.0, -9.81])]
    if gravity != list(model.opt.gravity):
        raise ValueError("plant.gravity = %r: the MJCF's gravity is %r" % (gravity, list(model.opt.gravity)))
    theta_model = model_theta(model, names)
    bad = ~(np.abs(theta_model - theta_true) <= 1e-9 * np.maximum(np.abs(theta_true), 1.0))
    if bad.any():
        raise ValueError("the scenario's true arm is not the MJCF model: %s" % ", ".join(
            "%s = %r (scenario) vs %r (MJCF)" % (names[j], float(theta_true[j]), float(theta_model[j]))
            for j in np.flatnonzero(bad)))


def simulate_mujoco(model, arm, reference, doc, mujoco_substeps=None, integrator="rk4", friction="tanh",
                    delay_substeps=0):
    """The sampled loop of dcarc (crates/dcarc-sim/src/sim/mod.rs, "Sampled mode"; the arm's
    hooks in crates/dcarc-sim/src/arm/run/) with MuJoCo as the plant. For k = 0 … K−1, t_k = k
    T_s: sample (sensors), reference q_d(t_k), the controller's step → τ_k, log (true state at
    t_k), hold τ_k over ``mujoco_substeps`` MuJoCo steps of T_s / mujoco_substeps (default: the
    scenario's substeps, i.e. dcarc's RK4 step). A final row at t_end. ``delay_substeps = N``
    applies τ_k only N MuJoCo steps after t_k (τ_{k−1} held meanwhile, zero before the first
    sample): a computation delay, which dcarc's loop does not model, for measuring what a
    sampling-phase difference does.
    Returns a dict of numpy arrays: t, q, dq, q_d, e, tau, theta_hat."""
    sim = doc["simulation"]
    ts = float(sim["sample_period"])
    t_end = float(sim["t_end"])
    substeps = int(mujoco_substeps or sim.get("substeps", 10))
    n = model.nv
    ratio = t_end / ts
    k_total = max(int(math.ceil(ratio - 1e-9 * max(ratio, 1.0))), 1)
    if abs(k_total * ts - t_end) > 1e-9 * t_end:
        raise ValueError("t_end = %g is not a whole number of samples of %g s (dcarc shortens the last one)" % (t_end, ts))

    model.opt.timestep = ts / substeps
    model.opt.integrator = INTEGRATORS[integrator]
    data = mujoco.MjData(model)
    q_d, dq_d, _ = reference(0.0)
    plant = doc.get("plant", {})
    data.qpos[:] = plant.get("q0", q_d)
    data.qvel[:] = plant.get("dq0", dq_d)
    sensors = JointSensors(doc.get("sensor", {}), n, ts)
    if not 0 <= delay_substeps < substeps:
        raise ValueError("delay_substeps = %d: 0 <= delay < %d MuJoCo steps per sample" % (delay_substeps, substeps))

    rows = k_total + 1
    log = {k: np.zeros((rows, n)) for k in ("q", "dq", "q_d", "e", "tau")}
    log["t"] = np.zeros(rows)
    log["theta_hat"] = np.zeros((rows, arm.num_params))
    with CoulombFriction(model, friction):
        mujoco.mj_forward(model, data)
        for k in range(k_total):
            tk = k * ts
            q, dq = data.qpos.copy(), data.qvel.copy()
            q_m, dq_m = sensors.measure(q, dq)
            q_d, dq_d, ddq_d = reference(tk)
            log["theta_hat"][k] = arm.theta_hat
            tau = arm.step(tk, q_m, dq_m, q_d, dq_d, ddq_d)
            log["t"][k], log["q"][k], log["dq"][k], log["q_d"][k], log["tau"][k] = tk, q, dq, q_d, tau
            for j in range(substeps):
                if j == delay_substeps:
                    data.ctrl[:] = tau
                mujoco.mj_step(model, data)
            if not np.all(np.isfinite(data.qpos)):
                raise RuntimeError("MuJoCo diverged after t = %g s" % tk)
        q_d, _, _ = reference(t_end)
        log["t"][-1], log["q"][-1], log["dq"][-1], log["q_d"][-1] = t_end, data.qpos, data.qvel, q_d
        log["theta_hat"][-1] = arm.theta_hat
        log["tau"][-1] = np.nan  # dcarc's final row evaluates, does not apply, the law
    log["e"] = log["q"] - log["q_d"]
    return log


# ---------------------------------------------------------------------------
# the comparison


def dcarc_log(result, n, params):
    """The same columns from dcarc's trajectory."""
    stack = lambda fmt: np.column_stack([result[fmt % (i + 1)] for i in range(n)])
    return {
        "t": np.asarray(result["t"]),
        "q": stack("q%d"), "dq": stack("dq%d"), "q_d": stack("q_d%d"), "e": stack("e%d"), "tau": stack("tau%d"),
        "theta_hat": np.column_stack([np.asarray(result["theta_hat[%s]" % p]) for p in params] or [np.zeros((len(result["t"]), 0))]),
    }


def compare(mj, dc):
    """Differences of the two runs at the common sample times (they must be the same grid)."""
    if mj["t"].shape != dc["t"].shape or np.abs(mj["t"] - dc["t"]).max() > 1e-12:
        raise ValueError("the two runs are not on the same time grid (%d and %d rows)" % (len(mj["t"]), len(dc["t"])))
    norm_mj = np.linalg.norm(mj["e"], axis=1)
    norm_dc = np.linalg.norm(dc["e"], axis=1)
    d_norm = np.abs(norm_mj - norm_dc)
    d_e = np.linalg.norm(mj["e"] - dc["e"], axis=1)
    d_tau = np.abs(mj["tau"][:-1] - dc["tau"][:-1]).max(axis=1)
    scale = np.maximum(np.abs(dc["theta_hat"]).max(axis=0, initial=0.0), 1e-300)
    d_theta = (np.abs(mj["theta_hat"] - dc["theta_hat"]) / scale).max(axis=1, initial=0.0)
    return {
        "max_norm_e_dcarc": float(norm_dc.max()),
        "rms_norm_e_dcarc": float(np.sqrt(np.mean(norm_dc**2))),
        "max_norm_e_mujoco": float(norm_mj.max()),
        "rms_norm_e_mujoco": float(np.sqrt(np.mean(norm_mj**2))),
        "max_diff_norm_e": float(d_norm.max()),
        "rms_diff_norm_e": float(np.sqrt(np.mean(d_norm**2))),
        "max_diff_e": float(d_e.max()),
        "max_diff_tau": float(d_tau.max()),
        "max_rel_diff_theta_hat": float(d_theta.max()),
        "t": mj["t"], "norm_e_mujoco": norm_mj, "norm_e_dcarc": norm_dc, "diff_norm_e": d_norm,
    }


def run(scenario_path=SCENARIO, model_path=MODEL, t_end=None, exact_sensing=False, integrator="rk4",
        friction="tanh", mujoco_substeps=None, delay_substeps=0, perturb_q0=0.0):
    """Both simulations and their comparison; returns (comparison dict, MuJoCo log, dcarc log).
    ``perturb_q0 = δ`` starts MuJoCo's arm at q(0) + (δ, −δ) rad (dcarc's at q(0)): the
    sensitivity measurement behind TOL_QUANTISED."""
    scenario, doc = load(scenario_path, t_end=t_end, exact_sensing=exact_sensing)
    model = load_model(model_path)
    result = scenario.run()
    params = result.summary["design"]["params"]
    check_plant(doc, model, params, np.array(result.summary["run"]["theta_true"]))
    arm = scenario.controller()
    if perturb_q0:
        q_d0, dq_d0, _ = scenario.reference(0.0)
        doc["plant"] = dict(doc["plant"])
        doc["plant"]["q0"] = list(np.asarray(doc["plant"].get("q0", q_d0), float) + perturb_q0 * np.array([1.0, -1.0]))
    mj = simulate_mujoco(model, arm, scenario.reference, doc, mujoco_substeps, integrator, friction, delay_substeps)
    dc = dcarc_log(result, model.nv, params)
    return compare(mj, dc), mj, dc


def plot(runs, path):
    """‖e‖(t) of both simulators and d(t) with its tolerance, one column per sensing mode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(runs), sharex=True, figsize=(6 * len(runs), 6), squeeze=False)
    for col, (label, cmp, tol) in enumerate(runs):
        a, b = axes[0, col], axes[1, col]
        a.plot(cmp["t"], cmp["norm_e_dcarc"], label="dcarc (scenario.run())")
        a.plot(cmp["t"], cmp["norm_e_mujoco"], "--", label="MuJoCo + dcarc.ArmController")
        a.set_title(label)
        a.set_ylabel("‖e‖ (rad)")
        a.legend()
        b.semilogy(cmp["t"], np.maximum(cmp["diff_norm_e"], 1e-17))
        b.axhline(tol["max"], color="r", lw=0.8, label="tolerance (max)")
        b.set_ylabel("|‖e‖_MuJoCo − ‖e‖_dcarc| (rad)")
        b.set_xlabel("t (s)")
        b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=SCENARIO, help="scenario file (default: %(default)s)")
    ap.add_argument("--model", default=MODEL, help="MJCF model (default: %(default)s)")
    ap.add_argument("--t-end", type=float, help="horizon in s (default: the scenario's)")
    ap.add_argument("--sensing", choices=["both", "scenario", "exact"], default="both",
                    help="the scenario's [sensor] (encoders), exact q, q' (no [sensor]), or both (default)")
    ap.add_argument("--integrator", choices=sorted(INTEGRATORS), default="rk4", help="MuJoCo's integrator (default: rk4)")
    ap.add_argument("--friction", choices=["tanh", "frictionloss"], default="tanh",
                    help="Coulomb friction in MuJoCo: dcarc's f_c tanh(q'/v_c) (default) or MuJoCo's frictionloss")
    ap.add_argument("--mujoco-substeps", type=int, help="MuJoCo steps per sample (default: the scenario's substeps)")
    ap.add_argument("--delay-substeps", type=int, default=0,
                    help="apply each tau this many MuJoCo steps late (a computation delay; default 0)")
    ap.add_argument("--perturb-q0", type=float, default=0.0,
                    help="start MuJoCo's arm at q(0) + (d, -d) rad (default 0)")
    ap.add_argument("--plot", action="store_true", help="write mujoco_planar2.png (needs matplotlib)")
    ap.add_argument("--out", default=".", help="directory for mujoco_planar2_<sensing>.csv and the plot (default: .)")
    args = ap.parse_args(argv)

    modes = ["scenario", "exact"] if args.sensing == "both" else [args.sensing]
    default = (args.integrator == "rk4" and args.friction == "tanh" and args.mujoco_substeps is None
               and args.delay_substeps == 0 and args.perturb_q0 == 0.0)
    os.makedirs(args.out, exist_ok=True)
    print("MuJoCo %s, integrator %s, friction %s%s" % (
        mujoco.__version__, args.integrator, args.friction,
        "" if default else " (non-default MuJoCo settings: a measurement, the tolerances are not checked)"))
    ok, runs = True, []
    for mode in modes:
        exact = mode == "exact"
        tol = tolerance(exact)
        cmp, mj, _ = run(args.scenario, args.model, args.t_end, exact, args.integrator, args.friction,
                         args.mujoco_substeps, args.delay_substeps, args.perturb_q0)
        n = mj["q"].shape[1]
        header = ["t"] + ["%s%d" % (c, i + 1) for c in ("q", "dq", "q_d", "e", "tau") for i in range(n)]
        table = np.column_stack([mj["t"]] + [mj[c] for c in ("q", "dq", "q_d", "e", "tau")])
        csv = os.path.join(args.out, "mujoco_planar2_%s.csv" % mode)
        np.savetxt(csv, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
        label = "exact sensing" if exact else "the scenario's sensors (2^17-count encoders)"
        runs.append((label, cmp, tol))
        good = within(cmp, tol)
        ok = ok and good
        print()
        print(label)
        print("                       dcarc         MuJoCo")
        print("  max ‖e‖ (rad)  %13.6e  %13.6e" % (cmp["max_norm_e_dcarc"], cmp["max_norm_e_mujoco"]))
        print("  RMS ‖e‖ (rad)  %13.6e  %13.6e" % (cmp["rms_norm_e_dcarc"], cmp["rms_norm_e_mujoco"]))
        print("  d = |‖e‖_MuJoCo − ‖e‖_dcarc|: max %.3e rad, RMS %.3e rad; tolerance max %.0e%s rad" % (
            cmp["max_diff_norm_e"], cmp["rms_diff_norm_e"], tol["max"],
            ", RMS %.0e" % tol["rms"] if "rms" in tol else ""))
        print("  max ‖e_MuJoCo − e_dcarc‖ = %.3e rad, max |Δτ| = %.3e N m, max relative |Δθ̂| = %.3e" % (
            cmp["max_diff_e"], cmp["max_diff_tau"], cmp["max_rel_diff_theta_hat"]))
        if default:
            print("  within the tolerance:", "yes" if good else "NO")
        print("  wrote", csv)
    if args.plot:
        png = os.path.join(args.out, "mujoco_planar2.png")
        plot(runs, png)
        print("wrote", png)
    return 0 if ok or not default else 1


if __name__ == "__main__":
    sys.exit(main())
