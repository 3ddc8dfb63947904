"""dcarc's DCARC controller inside a python-control loop.

The first-order case of the peer comparison (bench/peers/peers.py, repeated
from crates/dcarc-sim/examples/peer_case.rs; as a scenario file:
examples/peer_first_order.toml):

    plant       x' = φ(x)ᵀθ + Δ(t) + u,   φ(x) = [1, sin 2x, tanh(x/0.05), x|x|],
                Δ(t) = 0.2 sin(2π·2 t)
    reference   y_d = sin(2π·0.25 t) + 0.3 sin(2π·0.7 t + 1)
    controller  DCARC (docs/theory.md §3): u = ẏ_d − φ_dᵀθ̂ − k_s1 z − h tanh(0.2785 h z/ε),
                θ̂' = Proj(Γ φ_d z),  z = x − y_d,  φ_d = φ(y_d)           (11), (12), (15), (3)–(4)

built as three python-control `nlsys` blocks and interconnected:

    reference  (static)      outputs y_d, dy_d        from scenario.reference(t)
    controller (4 states θ̂)  inputs x, y_d, dy_d      updfcn: ctrl.evaluate(...); ctrl.terms["theta_hat_dot"]
                             output u                 outfcn: ctrl.evaluate(...) (the continuous-time law)
    plant      (state x)     input u, output x        the user's own numpy model

`input_output_response` integrates the loop with scipy's RK45 (dense output at
the rows' times), and the result is compared with dcarc's own continuous-time
simulation of the same scenario (`scenario.run()`: Dormand–Prince 5(4), the
same tolerances). The controller block calls the same Rust law the simulator
calls; only the integrators differ, so the two trajectories agree to the
integration tolerance. The case keeps θ̂ inside its box (Γ = 2), where the
projection is inactive: python-control cannot clamp θ̂ between integrator steps
as dcarc's simulator does, and this script checks that the box was not reached.

    python python/examples/python_control_first_order.py [--out DIR] [--rtol 1e-10 --atol 1e-12]

prints the agreement (max |Δx|, max |Δθ̂| over the 1 001 rows) and writes
DIR/agreement.json and DIR/python_control_vs_dcarc.png.
"""

# %%
import argparse
import json
import math
import pathlib
import sys
import time

import control as ct
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dcarc  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "peer_first_order.toml"

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/python_control"))
parser.add_argument("--rtol", type=float, default=1e-10, help="solve_ivp rtol (the scenario's: 1e-10)")
parser.add_argument("--atol", type=float, default=1e-12, help="solve_ivp atol (the scenario's: 1e-12)")
args = parser.parse_args(sys.argv[1:] if __name__ == "__main__" else [])
args.out.mkdir(parents=True, exist_ok=True)

scenario = dcarc.load_scenario(str(SCENARIO))

# %% The plant: the user's own model (the true θ and the disturbance, unknown to
# the controller, which only knows the box θ_min ≤ θ ≤ θ_max and |Δ| ≤ δ = 0.2).
THETA = np.array([0.5, 1.0, -0.8, -0.3])
X0 = 0.3


def plant_rhs(t, x, u, params):
    xx = x[0]
    phi = np.array([1.0, math.sin(2.0 * xx), math.tanh(xx / 0.05), xx * abs(xx)])
    return np.array([phi @ THETA + 0.2 * math.sin(2.0 * math.pi * 2.0 * t) + u[0]])


plant = ct.nlsys(plant_rhs, lambda t, x, u, params: x, inputs=["u"], outputs=["x"],
                 states=["x"], name="plant")

# %% The reference: the scenario's own (exact derivatives), a static block.
reference = ct.nlsys(None, lambda t, x, u, params: scenario.reference(t),
                     inputs=0, outputs=["y_d", "dy_d"], name="reference")

# %% The controller: dcarc's DCARC law, designed from the scenario's [controller]
# section, evaluated in continuous time at the block's own state θ̂.
ctrl = scenario.controller()
P = ctrl.num_params
theta_min, theta_max = ctrl.theta_box
theta_hat0 = ctrl.theta_hat  # the box midpoint, as the simulator starts


def controller_rhs(t, theta_hat, inputs, params):
    x, y_d, dy_d = inputs
    ctrl.evaluate(t, x, [y_d, dy_d], theta_hat=theta_hat)
    return ctrl.terms["theta_hat_dot"]  # Proj(Γ φ_d z), (3)–(4)


def controller_out(t, theta_hat, inputs, params):
    x, y_d, dy_d = inputs
    return np.array([ctrl.evaluate(t, x, [y_d, dy_d], theta_hat=theta_hat)])


controller = ct.nlsys(controller_rhs, controller_out, inputs=["x", "y_d", "dy_d"],
                      outputs=["u"], states=[f"theta_hat{i + 1}" for i in range(P)],
                      name="controller")

loop = ct.interconnect([reference, controller, plant], inplist=[],
                       outlist=["plant.x", "controller.u", "reference.y_d"], name="dcarc_loop")

# %% dcarc's own simulation of the same scenario, then python-control's.
t0 = time.perf_counter()
run = scenario.run()
wall_dcarc = time.perf_counter() - t0
T = np.asarray(run["t"])

x_init = np.zeros(loop.nstates)
x_init[loop.find_state("plant_x")] = X0
for i in range(P):
    x_init[loop.find_state(f"controller_theta_hat{i + 1}")] = theta_hat0[i]
t0 = time.perf_counter()
resp = ct.input_output_response(loop, T, 0.0, x_init, solve_ivp_method="RK45",
                                solve_ivp_kwargs=dict(rtol=args.rtol, atol=args.atol))
wall_ct = time.perf_counter() - t0
x_ct = resp.states[loop.find_state("plant_x")]
th_ct = np.array([resp.states[loop.find_state(f"controller_theta_hat{i + 1}")] for i in range(P)])
u_ct = resp.outputs[1]

# %% Agreement.
x_dc = np.asarray(run["x1"])
th_dc = np.array([run[f"theta_hat{i + 1}"] for i in range(P)])
dx = np.abs(x_ct - x_dc)
dth = np.abs(th_ct - th_dc)
margin = float(min((th_ct - theta_min[:, None]).min(), (theta_max[:, None] - th_ct).min()))
result = {
    "scenario": str(SCENARIO.relative_to(ROOT)),
    "rows": int(T.size),
    "rtol": args.rtol,
    "atol": args.atol,
    "max_abs_diff_x": float(dx.max()),
    "max_abs_diff_theta_hat": float(dth.max()),
    "max_abs_diff_e": float(np.abs((x_ct - run["y_d"]) - run["e"]).max()),
    "theta_hat_box_margin": margin,
    "rms_e_python_control": float(np.sqrt(np.mean((x_ct - run["y_d"]) ** 2))),
    "wall_s_python_control": wall_ct,
    "wall_s_dcarc_run": wall_dcarc,
    "control_version": ct.__version__,
}
(args.out / "agreement.json").write_text(json.dumps(result, indent=2) + "\n")
print(f"python-control {ct.__version__} input_output_response (RK45, rtol {args.rtol:g}, "
      f"atol {args.atol:g}) against dcarc's scenario.run() (dopri5), {T.size} rows:")
print(f"  max |x_ct - x_dcarc|           = {result['max_abs_diff_x']:.3e}")
print(f"  max |theta_hat_ct - theta_hat| = {result['max_abs_diff_theta_hat']:.3e}")
print(f"  theta_hat stayed inside its box by >= {margin:.3f} (projection never active)"
      if margin > 0 else "  WARNING: theta_hat reached its box: python-control cannot clamp it")
print(f"  wall time: python-control {wall_ct:.2f} s, dcarc {wall_dcarc * 1e3:.1f} ms")

# %% A figure: both trajectories and their difference.
fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.4), sharex=True)
ax = axes[0]
ax.plot(T, run["y_d"], "k--", lw=0.9, label=r"reference $y_d$")
ax.plot(T, x_dc, color="C0", lw=1.6, label="x, dcarc scenario.run() (dopri5)")
ax.plot(T, x_ct, color="C1", lw=0.8, ls="-.", label="x, python-control loop (RK45)")
ax.set_ylabel("output x (units of y)")
ax.legend(loc="upper right", fontsize=8)
ax.grid(True, alpha=0.3)
ax.set_title("(a) the same DCARC loop, two simulators", fontsize=9, loc="left")
ax = axes[1]
ax.semilogy(T, np.maximum(dx, 1e-17), color="C0", lw=0.9, label=r"$|x_{ct} - x_{dcarc}|$")
ax.semilogy(T, np.maximum(dth.max(axis=0), 1e-17), color="C2", lw=0.9,
            label=r"$\max_i |\hat\theta_{i,ct} - \hat\theta_{i,dcarc}|$")
ax.axhline(args.rtol, color="0.4", ls=":", lw=1.0, label=f"rtol = {args.rtol:g}")
ax.set_xlabel("time t [s]")
ax.set_ylabel("difference (log)")
ax.legend(loc="lower right", fontsize=8, ncol=3)
ax.grid(True, alpha=0.3)
ax.set_title("(b) their difference: integration error only", fontsize=9, loc="left")
fig.tight_layout()
fig.savefig(args.out / "python_control_vs_dcarc.png", dpi=150)
plt.close(fig)
