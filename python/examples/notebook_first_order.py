# %% [markdown]
# # First-order DCARC against ARC, from Python
#
# A notebook in script form (cells marked `# %%`: VS Code, Spyder and Jupytext
# open it as one). It runs two shipped scenarios with `dcarc.load_scenario(...).run()`
# — the same plant
#
#     x' = θ₁ + θ₂ sin 2x + θ₃ tanh(x/0.05) + θ₄ x|x| + Δ(t) + u,  |Δ| ≤ δ = 0.2,
#
# under DCARC (examples/first_order_dcarc.toml, docs/theory.md §3, Theorem 2) and
# under ARC (examples/first_order_arc.toml, §2, Theorem 1) — and draws the tracking
# error against the bound each theorem guarantees (part A):
#
#     |e(t)| ≤ c·√(V envelope(t)),   V = ½z²,  c = √2  (the design's `e1_per_sqrt_vs`),
#
# with the envelope of V the simulator logs (`v_envelope` column; for n = 1 the
# bound (9) of Theorems 1 and 2, z² ≤ e^{−2kt} z(0)² + (ε/k)(1 − e^{−2kt})) and
# the predicted final bound √(ε/k). The numbers are those `dcarc run` writes to summary.json.
#
#     python python/examples/notebook_first_order.py --out out/notebook
#
# writes `tracking_error.png` (|e| of both laws against the bound),
# `estimates.png` (θ̂ in its box) and `metrics.json`,
# and prints a metrics table.

# %%
import argparse
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dcarc  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
LAWS = {  # label -> scenario file (the same plant, reference and k, ε)
    "DCARC": ROOT / "examples" / "first_order_dcarc.toml",
    "ARC": ROOT / "examples" / "first_order_arc.toml",
}
# The summary.json metrics printed and written to metrics.json.
METRICS = ["rms_e", "max_e", "rms_e_final", "max_e_final", "max_u", "rms_u", "chattering"]

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/notebook_first_order"))
args = parser.parse_args(sys.argv[1:] if __name__ == "__main__" else [])
args.out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## Run both scenarios
# `run()` returns a `RunResult`: the columns of trajectory.csv as numpy arrays,
# `summary` (summary.json as a dict) and `guarantee` (which theorem covers the run
# and whether its envelope held at every integrator step).

# %%
runs = {}
for law, path in LAWS.items():
    sc = dcarc.load_scenario(str(path))
    design = sc.design()
    r = sc.run()
    runs[law] = {"result": r, "design": design}
    g = r.guarantee
    print(f"{law}: Theorem {g['theorem']}, covered={g['covered']}, held={g['held']}: {g['statement']}")

# %% [markdown]
# ## The metrics, as `dcarc run` prints them

# %%
table = {}
for law, d in runs.items():
    s = d["result"].summary
    m = s["run"]["metrics"]
    table[law] = {k: m[k] for k in METRICS}
    table[law]["predicted_final_e1"] = s["guarantee"]["predicted_final_e1"]
    table[law]["guarantee_held"] = s["guarantee"]["held"]
    table[law]["theta_error_final"] = s["run"]["theta_error_final"]

cols = METRICS + ["predicted_final_e1", "theta_error_final"]
print(f"{'metric':<20}" + "".join(f"{law:>18}" for law in table))
for k in cols:
    print(f"{k:<20}" + "".join(f"{table[law][k]:>18.9g}" for law in table))
print(f"{'guarantee_held':<20}" + "".join(f"{str(table[law]['guarantee_held']):>18}" for law in table))
ratio = table["ARC"]["rms_e_final"] / table["DCARC"]["rms_e_final"]
print(f"final RMS error, ARC / DCARC: {ratio:.3g}")
(args.out / "metrics.json").write_text(json.dumps(table, indent=2) + "\n")

# %% [markdown]
# ## Tracking error against the guaranteed bound
# Both laws on one log axis (the error spans five decades): the bound of part A
# is the same for both (same k, ε and z(0)), so the comparison is direct. The
# bound decays as e^{−kt} to √(ε/k) within ≈ 0.2 s; panel (b) zooms on it.

# %%
styles = {"DCARC": dict(color="C0", lw=0.8, zorder=3), "ARC": dict(color="C3", lw=0.8, alpha=0.8)}
fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.4), gridspec_kw={"height_ratios": [1.4, 1.0]})
d0 = runs["DCARC"]
t0 = d0["result"]["t"]
c = d0["design"]["e1_per_sqrt_vs"]
bound = c * np.sqrt(np.maximum(d0["result"]["v_envelope"], 0.0))
final = d0["result"].guarantee["predicted_final_e1"]
for ax, xlim, ylim in zip(axes, [(0.0, t0[-1]), (0.0, 0.25)], [(1e-6, 3.0), (1e-5, 0.2)]):
    for law in ["ARC", "DCARC"]:
        r = runs[law]["result"]
        # |e| = 0 at an isolated crossing would be -inf on a log axis: floor it.
        ax.semilogy(r["t"], np.maximum(np.abs(r["e"]), 1e-12),
                    label=rf"$|e|$, {law} (Theorem {r.guarantee['theorem']})", **styles[law])
    ax.semilogy(t0, bound, "k--", lw=1.3, zorder=4,
                label=r"guaranteed bound $\sqrt{2}\,\sqrt{V_\mathrm{env}(t)}$, $V = z^2/2$")
    ax.axhline(final, color="0.3", ls=":", lw=1.3, zorder=4,
               label=rf"predicted final bound $\sqrt{{\varepsilon/k}}$ = {final:.3g}")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"tracking error $|e| = |y - y_d|$")
    ax.grid(True, which="major", alpha=0.3)
axes[0].set_title("(a) the whole run: final RMS |e| "
                  f"{table['DCARC']['rms_e_final']:.2e} (DCARC) vs "
                  f"{table['ARC']['rms_e_final']:.2e} (ARC), bounds held: "
                  f"{table['DCARC']['guarantee_held']}, {table['ARC']['guarantee_held']}",
                  fontsize=9, loc="left")
axes[1].set_title("(b) the first 0.25 s: the transient inside the envelope", fontsize=9, loc="left")
axes[0].legend(loc="upper right", fontsize=8, ncol=2, framealpha=0.95)
fig.suptitle("First-order plant, continuous time: DCARC vs ARC against their guarantees",
             fontsize=11)
fig.tight_layout()
fig.savefig(args.out / "tracking_error.png", dpi=150)
plt.close(fig)

# %% [markdown]
# ## Parameter estimates in their box
# θ̂ᵢ normalised to the box [θ_min,i, θ_max,i] of assumption A1 (0 and 1 are its
# faces; projection (4) keeps θ̂ inside), the true θᵢ dashed. The two files adapt
# at different rates (Γ = 200 I under DCARC, 20 I under ARC), so this is no
# like-for-like comparison of the estimators; the error bounds above hold for any Γ.

# %%
try:
    import tomllib  # Python >= 3.11; on 3.10 the raw estimates are drawn
except ImportError:
    tomllib = None

fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.2), sharey=True)
for ax, (law, d) in zip(axes, runs.items()):
    r = d["result"]
    theta = np.array(r.summary["run"]["theta_true"])
    if tomllib is not None:
        plant = tomllib.loads(LAWS[law].read_text())["plant"]
        lo, span = np.array(plant["theta_min"]), np.subtract(plant["theta_max"], plant["theta_min"])
    else:
        lo, span = np.zeros_like(theta), np.ones_like(theta)
    for i in range(len(theta)):
        ax.plot(r["t"], (r[f"theta_hat{i + 1}"] - lo[i]) / span[i], color=f"C{i}", lw=0.9,
                label=rf"$\hat\theta_{i + 1}$")
        ax.axhline((theta[i] - lo[i]) / span[i], color=f"C{i}", ls="--", lw=0.8)
    ax.set_title(f"{law} (true values dashed)", fontsize=10)
    ax.set_ylim(0.0, 1.0)  # the faces of the box
    ax.set_xlabel("time t [s]")
    ax.grid(True, alpha=0.3)
axes[0].set_ylabel(r"$(\hat\theta_i - \theta_{\min,i})\,/\,(\theta_{\max,i} - \theta_{\min,i})$"
                   if tomllib is not None else r"$\hat\theta_i$")
axes[1].legend(loc="lower right", fontsize=8, ncol=4)
fig.tight_layout()
fig.savefig(args.out / "estimates.png", dpi=150)
plt.close(fig)
print(f"wrote {args.out / 'tracking_error.png'}, {args.out / 'estimates.png'}, "
      f"{args.out / 'metrics.json'}")
