"""The Python package against Rust and the CLI, side by side in one run.

1. One `Controller.step` call from Python (first-order DCARC of
   examples/first_order_dcarc_sampled.toml: `scenario.controller()`, x a float,
   y_d a numpy array) against the same step in Rust (the same designed
   controller and inputs, timed in-process by
   crates/dcarc-sim/examples/step_timing.rs). Target (issue 15): < 2 µs.
2. One `ArmController.step` of the 6-joint PUMA 560 (examples/arm/puma560_dcarc.toml,
   T_s = 1 ms, numpy arrays in, a numpy τ out) against the same step in Rust.
3. A whole `scenario.run()` against `dcarc run` of the same file (a subprocess
   of the release binary, which also writes trajectory.csv, summary.json and
   the plots), with the simulation-only `wall_time_s` of both summaries.

Each Python figure is the median over repetitions of a batch of consecutive
calls in a plain `for` loop (the loop's own cost is printed as "loop alone");
the Rust batch runs right before it in the same process tree. Both sides sum
their u (τ) as a checksum, compared here: the same work was timed.

Usage: bench.py --step-timing BIN --cli BIN [--steps N] [--reps R] [--out DIR]
(bench/python/run.sh builds both binaries and the extension in release.)
"""

import argparse
import json
import math
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import dcarc

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIRST = ROOT / "examples" / "first_order_dcarc_sampled.toml"
PUMA = ROOT / "examples" / "arm" / "puma560_dcarc.toml"
RUNS = [ROOT / "examples" / "first_order_dcarc.toml", FIRST, PUMA]
ARM_DT = 1e-3


def rust_steps(binary, path, steps, reps, dt=None):
    cmd = [binary, str(path), str(steps), str(reps)] + ([repr(dt)] if dt else [])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def median_ns(fn, steps, reps):
    """Median (and spread) over reps of the time per call of fn() (which runs `steps` calls)."""
    per = []
    result = None
    for _ in range(reps):
        t0 = time.perf_counter_ns()
        result = fn()
        per.append((time.perf_counter_ns() - t0) / steps)
    per.sort()
    return {"median_ns": statistics.median(per), "min_ns": per[0], "max_ns": per[-1]}, result


def bench_first_order(step_timing, steps, reps):
    sc = dcarc.load_scenario(str(FIRST))
    ts = sc.controller().sample_period
    t = [k * ts for k in range(steps)]
    yd = [sc.reference(tk) for tk in t]                      # numpy [y_d, ẏ_d]
    x = [float(r[0]) + 0.01 * math.sin(2.0 * math.pi * tk) for r, tk in zip(yd, t)]
    yd_list = [[float(v) for v in r] for r in yd]
    rows = list(zip(t, x, yd))
    rows_list = list(zip(t, x, yd_list))

    def python_loop(inputs):
        ctrl = sc.controller()
        step = ctrl.step
        s = 0.0
        for tk, xk, ydk in inputs:
            s += step(tk, xk, ydk)
        return s

    def loop_alone():
        s = 0.0
        for tk, xk, ydk in rows:
            s += xk
        return s

    rust = rust_steps(step_timing, FIRST, steps, reps)
    py, s_py = median_ns(lambda: python_loop(rows), steps, reps)
    pyl, _ = median_ns(lambda: python_loop(rows_list), steps, reps)
    loop, _ = median_ns(loop_alone, steps, reps)
    return {
        "scenario": str(FIRST.relative_to(ROOT)),
        "rust_ns": rust["median_ns_per_step"],
        "rust_ns_all": rust["ns_per_step"],
        "python_numpy": py,
        "python_list": pyl,
        "loop_alone": loop,
        "checksum_rust": rust["checksum"],
        "checksum_python": s_py,
    }


def bench_puma(step_timing, steps, reps):
    sc = dcarc.load_scenario(str(PUMA))
    n = sc.controller().joints
    rows = []
    for k in range(steps):
        tk = k * ARM_DT
        q_d, dq_d, ddq_d = sc.reference(tk)
        q = q_d + 0.01 * np.sin(2.0 * math.pi * tk + np.arange(n))
        rows.append((tk, q, dq_d.copy(), q_d, dq_d, ddq_d))

    taus = [None] * steps

    def python():
        arm = sc.controller()
        step = arm.step
        k = 0
        for tk, q, dq, q_d, dq_d, ddq_d in rows:
            taus[k] = step(tk, q, dq, q_d, dq_d, ddq_d, dt=ARM_DT)
            k += 1
        return None

    def loop_alone():
        k = 0
        for tk, q, dq, q_d, dq_d, ddq_d in rows:
            taus[k] = q
            k += 1
        return None

    rust = rust_steps(step_timing, PUMA, steps, reps, dt=ARM_DT)
    loop, _ = median_ns(loop_alone, steps, reps)
    py, _ = median_ns(python, steps, reps)
    s_py = float(sum(t.sum() for t in taus))  # after the timing: numpy's sum costs ~1.5 µs
    return {
        "scenario": str(PUMA.relative_to(ROOT)),
        "joints": n,
        "rust_ns": rust["median_ns_per_step"],
        "rust_ns_all": rust["ns_per_step"],
        "python_numpy": py,
        "loop_alone": loop,
        "checksum_rust": rust["checksum"],
        "checksum_python": s_py,
    }


def find_key(d, key):
    """The first value of `key` anywhere in a nested dict/list (summary.json)."""
    if isinstance(d, dict):
        if key in d:
            return d[key]
        d = list(d.values())
    if isinstance(d, list):
        for v in d:
            r = find_key(v, key)
            if r is not None:
                return r
    return None


def without(d, key):
    if isinstance(d, dict):
        return {k: without(v, key) for k, v in d.items() if k != key}
    if isinstance(d, list):
        return [without(v, key) for v in d]
    return d


def bench_run(cli, path, reps):
    sc = dcarc.load_scenario(str(path))
    py, cl, py_sim, cl_sim = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(reps):
            # Alternate the order: neither side always runs on a warm cache.
            for side in (("py", "cli") if i % 2 == 0 else ("cli", "py")):
                if side == "py":
                    t0 = time.perf_counter()
                    r = sc.run()
                    py.append(time.perf_counter() - t0)
                    py_sim.append(find_key(r.summary, "wall_time_s"))
                    sum_py = without(r.summary, "wall_time_s")
                else:
                    out = pathlib.Path(tmp) / "cli"
                    t0 = time.perf_counter()
                    subprocess.run([cli, "run", str(path), "--out", str(out), "--force", "--quiet"],
                                   check=True)
                    cl.append(time.perf_counter() - t0)
                    summary = json.loads((out / "summary.json").read_text())
                    cl_sim.append(find_key(summary, "wall_time_s"))
                    sum_cli = without(summary, "wall_time_s")
    load = dcarc.load_scenario
    t0 = time.perf_counter()
    load(str(path))
    t_load = time.perf_counter() - t0
    return {
        "scenario": str(path.relative_to(ROOT)),
        "python_run_s": statistics.median(py),
        "python_sim_s": statistics.median(py_sim),
        "cli_s": statistics.median(cl),
        "cli_sim_s": statistics.median(cl_sim),
        "load_scenario_s": t_load,
        "same_summary": sum_py == sum_cli,
    }


def fmt_ns(v):
    return f"{v:,.0f} ns" if v >= 1000 else f"{v:.1f} ns"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--step-timing", required=True, help="target/release/examples/step_timing")
    ap.add_argument("--cli", required=True, help="target/release/dcarc")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--reps", type=int, default=11)
    ap.add_argument("--run-reps", type=int, default=5)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "target" / "bench-python")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)

    first = bench_first_order(a.step_timing, a.steps, a.reps)
    puma = bench_puma(a.step_timing, max(a.steps // 10, 1000), a.reps)
    runs = [bench_run(a.cli, p, a.run_reps) for p in RUNS]
    env = {"python": platform.python_version(), "numpy": np.__version__,
           "dcarc": dcarc.__version__, "machine": platform.machine(),
           "load_average": os.getloadavg()}
    result = {"env": env, "first_order_step": first, "puma560_step": puma, "runs": runs}
    (a.out / "results.json").write_text(json.dumps(result, indent=2) + "\n")

    print(f"environment: {env}")
    print("\none controller step (median per call; Python in a for loop; ratio = Python / Rust)")
    print(f"{'controller':<44} {'Rust':>10} {'Python':>10} {'ratio':>7} {'loop alone':>11} {'checksums agree':>16}")
    for label, d, key in [
        ("first-order DCARC, y_d numpy (target < 2 µs)", first, "python_numpy"),
        ("first-order DCARC, y_d a list", first, "python_list"),
        (f"PUMA 560 DCARC, {puma['joints']} joints, numpy", puma, "python_numpy"),
    ]:
        p = d[key]["median_ns"]
        agree = math.isclose(d["checksum_rust"], d["checksum_python"], rel_tol=1e-12, abs_tol=1e-9)
        print(f"{label:<44} {fmt_ns(d['rust_ns']):>10} {fmt_ns(p):>10} {p / d['rust_ns']:>6.1f}x "
              f"{fmt_ns(d['loop_alone']['median_ns']):>11} {str(agree):>16}")
    print("\na whole run (median wall time; the CLI is a subprocess that also writes CSV, JSON and plots)")
    print(f"{'scenario':<42} {'run()':>9} {'dcarc run':>10} {'ratio':>7} {'sim only: py':>13} {'cli':>9} {'same summary':>13}")
    for r in runs:
        print(f"{r['scenario']:<42} {r['python_run_s'] * 1e3:>7.1f}ms {r['cli_s'] * 1e3:>8.1f}ms "
              f"{r['python_run_s'] / r['cli_s']:>6.2f}x {r['python_sim_s'] * 1e3:>11.1f}ms "
              f"{r['cli_sim_s'] * 1e3:>7.1f}ms {str(r['same_summary']):>13}")
    print(f"\nwrote {a.out / 'results.json'}")


if __name__ == "__main__":
    sys.exit(main())
