"""The scripts under python/examples/, run as a user runs them (a subprocess of
this interpreter), into a temporary directory; their numbers against the CLI's."""

import json
import math
import os
import pathlib
import re
import subprocess
import sys

import pytest

from support import ROOT, cli_binary  # noqa: E402
EXAMPLES = ROOT / "python" / "examples"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_example(name, *args):
    """Runs python/examples/NAME with ARGS; returns its stdout (fails on a non-zero exit)."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *map(str, args)],
        capture_output=True, text=True, cwd=ROOT,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, f"{name} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def assert_png(path, min_bytes=20_000):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path} is not a PNG"
    # A figure with axes, curves and text, not an empty canvas.
    assert len(data) > min_bytes, f"{path}: only {len(data)} bytes"


@pytest.fixture(scope="module")
def notebook(tmp_path_factory):
    out = tmp_path_factory.mktemp("notebook")
    stdout = run_example("notebook_first_order.py", "--out", out)
    return out, stdout


def test_notebook_writes_its_figures_and_metrics(notebook):
    out, _ = notebook
    assert_png(out / "tracking_error.png")
    assert_png(out / "estimates.png")
    table = json.loads((out / "metrics.json").read_text())
    assert set(table) == {"DCARC", "ARC"}
    for law in table.values():
        assert law["guarantee_held"] is True
        # The final error lies inside the predicted final bound √(ε/k) = √(0.005/10).
        assert law["max_e_final"] < law["predicted_final_e1"]
        assert law["predicted_final_e1"] == pytest.approx(math.sqrt(0.005 / 10.0), rel=1e-12)
    # DCARC's claim on this plant: a smaller final error than ARC's.
    assert table["DCARC"]["rms_e_final"] < table["ARC"]["rms_e_final"]


def printed_table(stdout):
    """The metrics table the notebook prints: {metric: [DCARC, ARC]} (floats)."""
    rows = {}
    for line in stdout.splitlines():
        m = re.fullmatch(r"(\w+)\s+(\S+)\s+(\S+)", line.strip())
        if m and m.group(1) not in ("metric", "guarantee_held"):
            rows[m.group(1)] = [float(m.group(2)), float(m.group(3))]
    return rows


def test_notebook_numbers_equal_the_cli_summary(notebook, tmp_path):
    """The numbers the notebook prints (9 significant digits) and writes
    (metrics.json, full precision) are those of `dcarc run`'s summary.json."""
    exe = cli_binary()
    if exe is None:
        pytest.skip("no dcarc binary in target/ (cargo build -p dcarc-cli)")
    out, stdout = notebook
    printed = printed_table(stdout)
    assert {"rms_e", "max_e", "rms_e_final", "max_e_final", "max_u", "chattering"} <= set(printed)
    table = json.loads((out / "metrics.json").read_text())
    for col, (law, toml) in enumerate([("DCARC", "first_order_dcarc.toml"),
                                       ("ARC", "first_order_arc.toml")]):
        cli_out = tmp_path / law
        subprocess.run([str(exe), "run", str(ROOT / "examples" / toml), "--out", str(cli_out),
                        "--force", "--quiet"], check=True)
        summary = json.loads((cli_out / "summary.json").read_text())
        metrics = summary["run"]["metrics"]
        for name, values in printed.items():
            want = metrics.get(name, summary["run"].get(name, summary["guarantee"].get(name)))
            assert want is not None, name
            assert values[col] == pytest.approx(want, rel=1e-8, abs=0.0), (law, name)
            assert table[law][name] == want, (law, name)  # same code, same bits
        assert table[law]["guarantee_held"] == summary["guarantee"]["held"]


def test_python_control_loop_agrees_with_dcarc(tmp_path):
    """dcarc's controller inside a python-control nlsys loop (RK45, rtol 1e-10)
    against dcarc's own continuous simulation of the same scenario (dopri5, the
    same tolerances): the same law, only the integrators differ."""
    stdout = run_example("python_control_first_order.py", "--out", tmp_path)
    res = json.loads((tmp_path / "agreement.json").read_text())
    assert res["rows"] == 1001 and res["rtol"] == 1e-10
    # Observed 1.5e-10 in x and 5e-12 in θ̂ (bench/peers: scipy against dcarc,
    # 1.2e-10); 1e-8 leaves room for another scipy's step choices.
    assert res["max_abs_diff_x"] < 1e-8, res
    assert res["max_abs_diff_theta_hat"] < 1e-8, res
    # The comparison is only like-for-like while the projection is inactive.
    assert res["theta_hat_box_margin"] > 0.0
    assert "max |x_ct - x_dcarc|" in stdout
    assert_png(tmp_path / "python_control_vs_dcarc.png")


def test_python_control_example_detects_a_wrong_law(tmp_path):
    """The agreement is not automatic: the same loop with the controller's k
    changed (k = 12 instead of 10) departs from dcarc's run by far more."""
    text = (ROOT / "examples" / "peer_first_order.toml").read_text()
    assert "k = 10.0" in text
    code = (EXAMPLES / "python_control_first_order.py").read_text()
    # Build the controller from a modified copy of the scenario; the reference
    # run stays the shipped file's.
    code = code.replace("ctrl = scenario.controller()",
                        "ctrl = dcarc.Scenario.from_toml(SCENARIO.read_text()"
                        ".replace('k = 10.0', 'k = 12.0')).controller()")
    assert "k = 12.0" in code
    script = tmp_path / "wrong.py"
    script.write_text(code.replace("pathlib.Path(__file__).resolve().parents[2]",
                                  f"pathlib.Path({str(ROOT)!r})"))
    proc = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--rtol", "1e-8",
                           "--atol", "1e-10"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    res = json.loads((tmp_path / "agreement.json").read_text())
    assert res["max_abs_diff_x"] > 1e-5, res
