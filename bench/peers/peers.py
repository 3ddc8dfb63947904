"""dcarc against the tools a control engineer would otherwise use, in one run.

The same first-order DCARC closed loop (docs/theory.md §3) as
crates/dcarc-sim/examples/peer_case.rs, written
  - with scipy `solve_ivp` and a plain numpy right-hand side,
  - with python-control (`nlsys` + `input_output_response`),
  - as a plain numpy fixed-step RK4 loop,
and run side by side with dcarc (the example, built in release by run.sh).

Output times: scipy (and python-control, which calls it) steps freely and
interpolates at t_eval with the RK45 dense output; dcarc's dopri5 does the
same (one `DormandPrince54::integrate_dense` call over the 10 s, the same
Dormand-Prince continuous extension). Both RK4 sides land on the output times.

Law (identical on both sides):
  z      = x - y_d
  phi_d  = [1, sin 2y_d, tanh(y_d/0.05), y_d|y_d|]
  u      = dy_d - phi_d.theta_hat - k_s1 z - h tanh(0.2785 h z / eps)      (11), (12), (15)
  h      = sum_i |phi_d,i| theta_M,i + delta                                 (14), element-wise
  k_s1   = k + delta_phi (delta_phi constant)
  dtheta_hat = Proj(Gamma phi_d z)                                          (3)-(4)
Plant: dx = phi(x).theta + 0.2 sin(2 pi 2 t) + u.

Projection: dcarc evaluates Proj in the rhs and clamps theta_hat into the box
after each integrator step. The Python rhs evaluates the same Proj; the RK4
loop clamps after each step like dcarc; scipy and python-control cannot clamp
between steps, so the case is chosen such that theta_hat never reaches the
box (Gamma = 2): this script checks it and reports the margin.

Usage: peers.py DCARC_EXAMPLE_BINARY OUT_DIR [--reps N]
"""

import json
import math
import os
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
import control as ct
import scipy

# ---- the case: every number repeated from peer_case.rs ---------------------
THETA = np.array([0.5, 1.0, -0.8, -0.3])
TH_MIN = np.array([-1.0, 0.0, -2.0, -1.0])
TH_MAX = np.array([1.0, 2.0, 0.0, 0.5])
TH_M = TH_MAX - TH_MIN
GAMMA = np.array([2.0, 2.0, 2.0, 2.0])
K, EPS, DELTA_PHI = 10.0, 0.05, 47.0
K_S1 = K + DELTA_PHI
DELTA = 0.2                      # bound told to the controller = disturbance amplitude
KAPPA = 0.2785
X0 = 0.3
TH0 = 0.5 * (TH_MIN + TH_MAX)    # default theta_hat(0): midpoint of the box
REF = [(1.0, 2 * math.pi * 0.25, 0.0), (0.3, 2 * math.pi * 0.7, 1.0)]
T_END, DT_OUT = 10.0, 0.01
N_OUT = int(round(T_END / DT_OUT))
T_OUT = np.array([j * DT_OUT if j < N_OUT else T_END for j in range(N_OUT + 1)])
Z0 = np.concatenate(([X0], TH0))

EVALS = [0]


def phi(x):
    return np.array([1.0, np.sin(2.0 * x), np.tanh(x / 0.05), x * abs(x)])


def rhs(t, z):
    """Closed loop [x, theta_hat] -> [dx, dtheta_hat] with plain numpy."""
    EVALS[0] += 1
    x = z[0]
    th = z[1:]
    y_d = 0.0
    dy_d = 0.0
    for a, w, ph in REF:
        y_d += a * np.sin(w * t + ph)
        dy_d += a * w * np.cos(w * t + ph)
    e = x - y_d
    phi_d = phi(y_d)
    h = np.abs(phi_d) @ TH_M + DELTA
    u = dy_d - phi_d @ th - K_S1 * e - h * np.tanh(KAPPA * h * e / EPS)
    g = GAMMA * (phi_d * e)
    blocked = ((th >= TH_MAX) & (g > 0.0)) | ((th <= TH_MIN) & (g < 0.0))
    dth = np.where(blocked, 0.0, g)
    dx = phi(x) @ THETA + 0.2 * np.sin(2.0 * math.pi * 2.0 * t) + u
    return np.concatenate(([dx], dth))


def run_scipy(rtol, atol):
    sol = solve_ivp(rhs, (0.0, T_END), Z0, method="RK45", t_eval=T_OUT, rtol=rtol, atol=atol)
    assert sol.success, sol.message
    return sol.y.T


CT_SYS = ct.nlsys(lambda t, x, u, params: rhs(t, x), None, states=5, inputs=0, outputs=5,
                  name="dcarc_loop")


def run_control(rtol, atol):
    resp = ct.input_output_response(CT_SYS, T_OUT, 0.0, Z0, solve_ivp_method="RK45",
                                    solve_ivp_kwargs=dict(rtol=rtol, atol=atol))
    return np.asarray(resp.states).T


def run_rk4(h_max):
    """Fixed-step RK4 exactly as dcarc's: equal steps inside each output
    interval (<= h_max), theta_hat clamped into the box after every step."""
    z = Z0.copy()
    out = np.empty((N_OUT + 1, 5))
    out[0] = z
    t = 0.0
    for j in range(1, N_OUT + 1):
        tj = T_OUT[j]
        span = tj - t
        n = max(1, math.ceil(abs(span) / h_max))
        h = span / n
        t0 = t
        for i in range(n):
            ti = t0 + i * h
            k1 = rhs(ti, z)
            k2 = rhs(ti + 0.5 * h, z + 0.5 * h * k1)
            k3 = rhs(ti + 0.5 * h, z + 0.5 * h * k2)
            k4 = rhs(ti + h, z + h * k3)
            z = z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            np.clip(z[1:], TH_MIN, TH_MAX, out=z[1:])
        t = tj
        out[j] = z
    return out


def timed(fn, reps):
    """Median and spread of the wall time of fn() (the simulation call only)."""
    times = []
    result = None
    for _ in range(reps):
        EVALS[0] = 0
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, times, EVALS[0]


def dcarc(binary, integrator, rtol, atol, step, reps, out_dir):
    csv = os.path.join(out_dir, f"dcarc_{integrator}_{rtol:g}.csv")
    res = subprocess.run([binary, integrator, repr(rtol), repr(atol), repr(step), str(reps), csv],
                         check=True, capture_output=True, text=True)
    info = json.loads(res.stdout)
    traj = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert traj.shape == (N_OUT + 1, 6), traj.shape
    assert np.allclose(traj[:, 0], T_OUT, rtol=0, atol=1e-12), "output times differ"
    return traj[:, 1:], info


def stats(times):
    s = sorted(times)
    return {"median_s": float(np.median(s)), "min_s": s[0], "max_s": s[-1], "n": len(s),
            "times_s": times}


def main():
    binary, out_dir = sys.argv[1], sys.argv[2]
    reps = int(sys.argv[sys.argv.index("--reps") + 1]) if "--reps" in sys.argv else 5
    os.makedirs(out_dir, exist_ok=True)
    cases = [
        ("dopri5", "RK45/dopri5", 1e-6, 1e-9, 0.0),
        ("dopri5", "RK45/dopri5", 1e-10, 1e-12, 0.0),
        ("rk4", "RK4 h=1e-3", 0.0, 0.0, 1e-3),
    ]
    results = []
    for integ, label, rtol, atol, step in cases:
        rust_traj, info = dcarc(binary, integ, rtol or 1e-8, atol or 1e-10, step or 1e-4,
                                max(reps, 11), out_dir)
        row = {"case": label, "rtol": rtol, "atol": atol, "step": step,
               "dcarc": {**stats(info["times_s"]), "rhs_evaluations": info["rhs_evaluations"]},
               "peers": {}}
        theta_margin = float(min((rust_traj[:, 1:] - TH_MIN).min(), (TH_MAX - rust_traj[:, 1:]).min()))
        row["dcarc"]["theta_hat_box_margin"] = theta_margin
        if integ == "dopri5":
            peers = [("scipy solve_ivp RK45", lambda: run_scipy(rtol, atol), reps),
                     ("python-control input_output_response RK45",
                      lambda: run_control(rtol, atol), max(3, reps // 2))]
        else:
            peers = [("numpy RK4 loop", lambda: run_rk4(step), max(3, reps // 2))]
        for name, fn, n in peers:
            traj, times, evals = timed(fn, n)
            diff = np.abs(traj - rust_traj)
            row["peers"][name] = {
                **stats(times),
                "rhs_evaluations": evals,
                "speedup_vs_dcarc": float(np.median(times) / row["dcarc"]["median_s"]),
                "max_abs_diff_x": float(diff[:, 0].max()),
                "max_abs_diff_theta_hat": float(diff[:, 1:].max()),
            }
        results.append(row)

    env = {"python": sys.version.split()[0], "numpy": np.__version__, "scipy": scipy.__version__,
           "control": ct.__version__}
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump({"env": env, "results": results}, f, indent=2)

    print(f"environment: {env}")
    print(f"{'case':<22} {'side':<44} {'median':>10} {'min':>10} {'max':>10} "
          f"{'rhs evals':>10} {'ratio':>9} {'max|dx|':>9} {'max|dθ̂|':>9}")
    for r in results:
        d = r["dcarc"]
        tag = f"{r['case']} {r['rtol']:g}" if r["rtol"] else r["case"]
        print(f"{tag:<22} {'dcarc (Rust)':<44} {d['median_s']*1e3:>8.3f}ms {d['min_s']*1e3:>8.3f}ms "
              f"{d['max_s']*1e3:>8.3f}ms {d['rhs_evaluations']:>10} {'1':>9} {'':>9} {'':>9}")
        for name, p in r["peers"].items():
            print(f"{'':<22} {name:<44} {p['median_s']*1e3:>8.1f}ms {p['min_s']*1e3:>8.1f}ms "
                  f"{p['max_s']*1e3:>8.1f}ms {p['rhs_evaluations']:>10} {p['speedup_vs_dcarc']:>8.0f}x "
                  f"{p['max_abs_diff_x']:>9.1e} {p['max_abs_diff_theta_hat']:>9.1e}")
        print(f"{'':<22} theta_hat stays inside the box by >= {d['theta_hat_box_margin']:.3f} "
              f"(projection never active)" if d["theta_hat_box_margin"] > 0 else
              f"{'':<22} WARNING: theta_hat reached the box; scipy/python-control cannot clamp")


if __name__ == "__main__":
    main()
