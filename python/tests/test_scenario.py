"""The Python package against the CLI: the same scenarios, the same numbers,
the same refusals (python/run_tests.sh runs this from the repository root)."""

import csv
import json
import math
import subprocess

import numpy as np
import pytest

import dcarc

from support import ROOT, cli_binary  # noqa: E402
FIRST = ROOT / "examples" / "first_order_dcarc.toml"
SAMPLED = ROOT / "examples" / "first_order_dcarc_sampled.toml"
ARM = ROOT / "examples" / "arm" / "planar2_dcarc.toml"


def cli_run(path, out):
    """`dcarc run path --out out`: (trajectory rows as dict of columns, summary dict)."""
    exe = cli_binary()
    if exe is None:
        pytest.skip("no dcarc binary in target/ (cargo build --release -p dcarc-cli)")
    subprocess.run(
        [str(exe), "run", str(path), "--out", str(out), "--force", "--quiet"],
        check=True,
    )
    with open(out / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {name: [r[i] for r in body] for i, name in enumerate(header)}
    with open(out / "summary.json") as f:
        summary = json.load(f)
    return header, cols, summary


# Summary fields that measure the machine, not the run.
WALL_CLOCK = {"wall_time_s"}


def without_wall_clock(x):
    if isinstance(x, dict):
        return {k: without_wall_clock(v) for k, v in x.items() if k not in WALL_CLOCK}
    if isinstance(x, list):
        return [without_wall_clock(v) for v in x]
    return x


def trapezoid_rms(t, e, t0):
    """√(∫e² dt / span) over t ≥ t0 by the trapezoid rule on the logged rows."""
    keep = t >= t0 - 1e-12
    tt, ee = t[keep], e[keep]
    integral = float(np.sum(0.5 * np.diff(tt) * (ee[1:] ** 2 + ee[:-1] ** 2)))
    return math.sqrt(integral / (tt[-1] - tt[0]))


@pytest.fixture(scope="module")
def first():
    return dcarc.load_scenario(FIRST).run()


# --- round trips ------------------------------------------------------------


def test_run_arrays_are_float64_numpy_with_the_csv_columns(first):
    assert first.columns[:5] == ["t", "y_d", "y", "e", "u"]
    assert first.columns[-1] == "status"
    assert first.n_rows == 10001  # t_end 20 s at output_interval 2 ms, both ends
    for name in first.columns:
        a = first[name]
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1
        assert a.shape == (first.n_rows,)
        assert np.array_equal(a, first.array(name), equal_nan=True)
    t = first["t"]
    assert t[0] == 0.0 and abs(t[-1] - 20.0) < 1e-9
    # e is y − y_d, column by column.
    np.testing.assert_allclose(first["e"], first["y"] - first["y_d"], rtol=0, atol=1e-12)


def test_arrays_are_read_only(first):
    with pytest.raises(ValueError):
        first["e"][0] = 1.0


def test_final_window_rms_recomputed_from_the_rows_continuous(first):
    m = first.summary["run"]["metrics"]
    # The metric integrates over every accepted integrator step (Hermite rule);
    # the rows are a 2 ms grid: trapezoids on them agree to well under 0.1 %.
    rms = trapezoid_rms(first["t"], first["e"], m["final_window_start"])
    assert rms == pytest.approx(m["rms_e_final"], rel=1e-3)
    assert float(np.max(np.abs(first["e"]))) <= m["max_e"] * (1 + 1e-9) + 1e-15


def test_final_window_rms_recomputed_from_the_rows_sampled_exactly():
    # Logged at every sample, the rows are the metric's evaluation points, so
    # the trapezoid rule on them is the metric itself (sampled mode uses it).
    text = SAMPLED.read_text().replace("output_interval = 0.002", "output_interval = 0.001")
    assert "output_interval = 0.001" in text
    r = dcarc.Scenario.from_toml(text).run()
    m = r.summary["run"]["metrics"]
    assert r.summary["mode"] == "sampled"
    rms = trapezoid_rms(r["t"], r["e"], m["final_window_start"])
    assert rms == pytest.approx(m["rms_e_final"], rel=1e-9)
    assert float(np.max(np.abs(r["e"]))) == pytest.approx(m["max_e"], rel=1e-12)


def test_summary_and_guarantee(first):
    s = first.summary
    assert s["scenario"] == "first_order_dcarc"
    assert s["controller"] == "dcarc" and s["mode"] == "continuous"
    assert s["status"] == first.status == "completed"
    assert first.guarantee == s["guarantee"]
    g = first.guarantee
    assert g["theorem"] == "2" and g["covered"] is True and g["held"] is True
    # A fresh dict each time: mutating one does not change the result.
    s["scenario"] = "changed"
    assert first.summary["scenario"] == "first_order_dcarc"
    assert json.loads(first.summary_json()) == first.summary


def test_run_equals_the_cli_trajectory_and_summary(tmp_path, first):
    header, cols, summary = cli_run(FIRST, tmp_path / "out")
    assert first.columns == header
    status_code = {"ok": 0.0, "saturated": 1.0, "fault": 2.0}
    for name in header:
        if name == "status":
            cli = np.array([status_code[v] for v in cols[name]])
        else:
            # The CSV writes the shortest round-trip form ({:e}): parsing is exact.
            cli = np.array([float(v) for v in cols[name]])
        assert np.array_equal(first[name], cli, equal_nan=True), name
    assert without_wall_clock(first.summary) == without_wall_clock(summary)


def test_manipulator_run_equals_the_cli(tmp_path):
    r = dcarc.load_scenario(ARM).run()
    header, cols, summary = cli_run(ARM, tmp_path / "arm")
    assert r.columns == header
    for name in ("t", "e1", "e2", "tau1", "tau2"):
        assert np.array_equal(r[name], np.array([float(v) for v in cols[name]])), name
    assert without_wall_clock(r.summary) == without_wall_clock(summary)


def test_design_is_the_report_of_design_json():
    sc = dcarc.load_scenario(FIRST)
    d = sc.design()
    assert sc.name == "first_order_dcarc" and sc.kind == "single_input"
    # λ_V and the predicted final bound of Theorem 2, the same numbers as the run's.
    g = sc.run().guarantee
    assert d["predicted_final_e1"] == pytest.approx(g["predicted_final_e1"], rel=1e-12)
    assert all(c["holds"] for c in d["conditions"])
    assert "vouched_before_run" in d and "warnings" in d
    exe = cli_binary()
    if exe is not None:
        out = subprocess.run(
            [str(exe), "design", str(FIRST), "--json"], check=True, capture_output=True, text=True
        )
        assert json.loads(out.stdout) == d.to_dict()
    # The typed accessors read the same numbers.
    assert isinstance(d, dcarc.DesignReport) and d.kind == "single_input"
    assert d.predicted_final_error == d["predicted_final_e1"]
    assert d.lambda_v == d["lambda_v"] == pytest.approx(20.0)  # λ_V = 2k, Theorem 2
    assert d.holds and all(isinstance(c, dcarc.Condition) for c in d.conditions)
    assert [c.name for c in d.conditions] == [c["name"] for c in d["conditions"]]
    assert d.theorem is None and "conditions hold" in repr(d)
    # to_dict() is a copy: changing it does not change the report.
    dd = d.to_dict()
    dd["k_s1"] = -1.0
    assert d.k_s1 == 10.0


def test_a_failed_design_condition_shows_in_the_report():
    # Theorem R-C's region condition (R-C) fails for a tiny e_max: reported, not hidden.
    text = ARM.read_text()
    assert "e_max = 0.3" in text
    text = text.replace("e_max = 0.3", "e_max = 1e-6")
    d = dcarc.Scenario.from_toml(text, base_dir=ARM.parent).design()
    failed = [c for c in d.conditions if not c.holds]
    assert d.kind == "manipulator" and not d.holds
    assert failed and all(c.lhs >= c.rhs or c.param == "e_max" for c in failed)
    assert "FAILED" in repr(d)


# --- manipulators -----------------------------------------------------------


def test_manipulator_scenario_runs_with_per_joint_columns():
    sc = dcarc.load_scenario(ARM)
    assert sc.kind == "manipulator"
    r = sc.run()
    for name in ("q1", "q2", "e1", "e2", "tau1", "tau2"):
        assert name in r and r[name].dtype == np.float64
    np.testing.assert_allclose(r["e1"], r["q1"] - r["q_d1"], rtol=0, atol=1e-12)
    s = r.summary
    assert s["plant"] == "manipulator" and s["status"] == "completed"
    joints = s["run"]["joints"]
    assert len(joints) == 2
    # The per-joint metric max |e_i| bounds the logged rows' |e_i|.
    for i, j in enumerate(joints, start=1):
        assert float(np.max(np.abs(r[f"e{i}"]))) <= j["max_e"] * (1 + 1e-9) + 1e-15
    d = sc.design()
    assert d["joints"] == s["design"]["joints"] and len(d["joints"]) == 2
    assert d.theorem == s["design"]["theorem"] and d.predicted_final_error == d["predicted_final_e"]


def test_manipulator_from_toml_resolves_urdf_against_base_dir():
    text = ARM.read_text()
    r1 = dcarc.Scenario.from_toml(text, base_dir=ARM.parent).run()
    r2 = dcarc.Scenario.from_toml(text, base_dir=str(ARM.parent)).run()
    assert np.array_equal(r1["e1"], r2["e1"])
    # From elsewhere the relative URDF path does not resolve: refused by key.
    with pytest.raises(dcarc.ScenarioError) as err:
        dcarc.Scenario.from_toml(text, base_dir=ROOT / "docs")
    assert err.value.key_path is not None and err.value.key_path.startswith("plant.")


# --- errors -----------------------------------------------------------------


def test_a_broken_rule_names_its_key_value_and_rule():
    text = FIRST.read_text().replace("k = 10.0", "k = -1.0")
    assert "k = -1.0" in text
    with pytest.raises(dcarc.ScenarioError) as err:
        dcarc.Scenario.from_toml(text)
    e = err.value
    assert isinstance(e, ValueError)
    assert e.kind == "field"
    assert e.key_path == "controller.k"
    assert e.value == "-1"
    assert e.rule and "k" in str(e)
    assert "controller.k" in str(e)
    assert e.snippet is not None and "k = -1.0" in e.snippet


def test_an_unknown_key_is_a_parse_error_with_its_path():
    text = FIRST.read_text().replace("epsilon = 0.005", "epsilonn = 0.005")
    with pytest.raises(dcarc.ScenarioError) as err:
        dcarc.Scenario.from_toml(text)
    assert err.value.kind == "parse"
    assert err.value.key_path == "controller.epsilonn"
    assert "epsilon" in str(err.value)  # the did-you-mean hint


def test_a_study_file_is_refused_as_such():
    study = next((ROOT / "examples" / "studies").glob("*.toml"))
    with pytest.raises(dcarc.ScenarioError) as err:
        dcarc.load_scenario(study)
    assert err.value.kind == "wrong_kind" and "study" in str(err.value)


def test_messages_equal_the_cli(tmp_path):
    exe = cli_binary()
    if exe is None:
        pytest.skip("no dcarc binary in target/")
    bad = tmp_path / "bad.toml"
    bad.write_text(FIRST.read_text().replace("k = 10.0", "k = -1.0"))
    out = subprocess.run([str(exe), "design", str(bad)], capture_output=True, text=True)
    assert out.returncode == 3  # invalid input
    with pytest.raises(dcarc.ScenarioError) as err:
        dcarc.load_scenario(bad)
    assert out.stderr.strip() == f"error: {err.value}"


def test_a_missing_file_is_file_not_found():
    with pytest.raises(FileNotFoundError) as err:
        dcarc.load_scenario(ROOT / "no_such_scenario.toml")
    assert "no_such_scenario.toml" in str(err.value)


def test_bad_argument_types_raise_type_error_naming_the_argument():
    with pytest.raises(TypeError, match="text"):
        dcarc.Scenario.from_toml(42)
    with pytest.raises(TypeError, match="base_dir"):
        dcarc.Scenario.from_toml(FIRST.read_text(), base_dir=3.5)
    with pytest.raises(TypeError, match="path"):
        dcarc.load_scenario(None)
    r = dcarc.load_scenario(FIRST).run()
    with pytest.raises(TypeError, match="name"):
        r.array(1)


def test_unknown_column_is_a_key_error_listing_the_columns(first):
    with pytest.raises(KeyError, match="theta_hat1"):
        first["no_such_column"]
    assert "e" in first and "no_such_column" not in first


def test_exception_classes():
    assert issubclass(dcarc.ScenarioError, ValueError)
    assert issubclass(dcarc.SimulationError, RuntimeError)
    assert issubclass(dcarc.InternalError, RuntimeError)
    assert dcarc.ScenarioError.__module__ == "dcarc"
    assert dcarc.ScenarioError.__name__ == "ScenarioError"
    # Raised from Python, the attributes exist (None).
    e = dcarc.ScenarioError("x")
    assert e.key_path is None and e.value is None and e.rule is None


def test_a_run_that_stops_early_raises_with_its_partial_result(tmp_path):
    text = FIRST.read_text().replace(
        "output_interval = 0.002", "output_interval = 0.002\ndivergence_bound = 0.5"
    )
    with pytest.raises(dcarc.SimulationError, match="diverged") as err:
        dcarc.Scenario.from_toml(text).run()
    r = err.value.result
    assert isinstance(r, dcarc.RunResult)
    assert r.status == "diverged" and "diverged" in r.summary["error"]
    # The rows stop where the run did, all inside the bound but the last ones near it.
    assert 0.0 < r["t"][-1] < 20.0
    assert np.all(np.abs(r["x1"]) <= 0.5)
    assert np.max(np.abs(r["x1"])) > 0.4
    exe = cli_binary()
    if exe is not None:
        bad = tmp_path / "diverges.toml"
        bad.write_text(text)
        out = subprocess.run(
            [str(exe), "run", str(bad), "--out", str(tmp_path / "o"), "--quiet"],
            capture_output=True,
            text=True,
        )
        assert out.returncode == 4  # failed run
        with open(tmp_path / "o" / "summary.json") as f:
            assert without_wall_clock(json.load(f)) == without_wall_clock(r.summary)


def test_a_rust_panic_is_an_internal_error_not_a_crash():
    from dcarc import _dcarc

    with pytest.raises(dcarc.InternalError, match="deliberate panic"):
        _dcarc._panic_inside_guard()
    # A plain `except Exception` catches it (pyo3's PanicException would not).
    try:
        _dcarc._panic_inside_guard()
    except Exception as e:  # noqa: BLE001
        assert isinstance(e, RuntimeError)
    # The interpreter and the package go on working.
    assert dcarc.load_scenario(FIRST).name == "first_order_dcarc"


def test_help_shows_the_docstrings():
    assert "trajectory.csv" in dcarc.Scenario.run.__doc__
    assert "design --json" in dcarc.Scenario.design.__doc__
    assert "base_dir" in dcarc.Scenario.from_toml.__doc__
    assert "key_path" in dcarc.ScenarioError.__doc__


# --- studies ----------------------------------------------------------------

STUDY = ROOT / "examples" / "studies" / "claim2_separation.toml"


def test_compare_returns_the_results_and_summary_tables():
    st = dcarc.compare(STUDY, threads=2)
    assert st.name == "claim2_separation"
    res = st.results
    # 2 controllers × 5 conditions × 1 seed, in job order.
    assert res.n_rows == 10
    assert res.columns[:6] == ["index", "controller", "condition", "seed", "params", "status"]
    assert np.array_equal(res["index"], np.arange(10.0))
    assert res["controller"] == ["DCARC"] * 5 + ["ARC"] * 5
    assert res["status"] == ["completed"] * 10
    assert res["rms_e_final"].dtype == np.float64
    # The first job is the base scenario with law = "dcarc" and Γ scaled by 0:
    # the same run as the scenario file with gamma = 0.
    text = FIRST.read_text().replace(
        "gamma = [200.0, 200.0, 200.0, 200.0]", "gamma = [0.0, 0.0, 0.0, 0.0]"
    )
    m = dcarc.Scenario.from_toml(text).run().summary["run"]["metrics"]
    assert res["rms_e_final"][0] == m["rms_e_final"]
    assert res["max_e"][0] == m["max_e"]
    # summary.csv: one row per controller × condition × metric; seeds = 1, so the
    # mean is the run's value.
    sm = st.summary
    rows = [
        i
        for i in range(sm.n_rows)
        if sm["controller"][i] == "DCARC"
        and sm["condition"][i] == "Gamma x0 (off)"
        and sm["metric"][i] == "rms_e_final"
    ]
    assert len(rows) == 1 and sm["mean"][rows[0]] == res["rms_e_final"][0]
    # Thread count does not change the numbers.
    one = dcarc.compare(STUDY, threads=1).results
    for name in res.columns:
        a, b = res[name], one[name]
        if isinstance(a, list):
            assert a == b, name
        else:
            assert np.array_equal(a, b, equal_nan=True), name


def test_compare_equals_the_cli_results_csv(tmp_path):
    exe = cli_binary()
    if exe is None:
        pytest.skip("no dcarc binary in target/")
    subprocess.run(
        [str(exe), "compare", str(STUDY), "--out", str(tmp_path / "c"), "--quiet"], check=True
    )
    res = dcarc.compare(STUDY).results
    with open(tmp_path / "c" / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == res.columns
    for i, name in enumerate(rows[0]):
        col = [r[i] for r in rows[1:]]
        ours = res[name]
        if isinstance(ours, list):
            assert ours == col, name
        else:
            assert np.array_equal(ours, np.array([float(v) for v in col]), equal_nan=True), name


def test_compare_errors():
    with pytest.raises(ValueError, match="threads"):
        dcarc.compare(STUDY, threads=0)
    with pytest.raises(TypeError, match="threads"):
        dcarc.compare(STUDY, threads="2")
    with pytest.raises(dcarc.ScenarioError) as err:
        dcarc.compare(FIRST)  # a scenario, not a study
    assert err.value.kind == "wrong_kind"
    with pytest.raises(FileNotFoundError):
        dcarc.compare(ROOT / "no_such_study.toml")


# --- pandas -----------------------------------------------------------------


def test_to_pandas_or_a_clear_import_error(first, monkeypatch):
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            first.to_pandas()
    else:
        df = first.to_pandas()
        assert list(df.columns) == first.columns
        assert np.array_equal(df["e"].to_numpy(), first["e"])
    # Without pandas (hidden from the import system), the message says what to do.
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        first.to_pandas()
