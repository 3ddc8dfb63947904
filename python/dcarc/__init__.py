"""dcarc: adaptive robust control (ARC) and desired compensation ARC (DCARC),
after Bin Yao, from Python.

The same Rust code as the ``dcarc`` command-line tool (no re-implementation):

- :func:`load_scenario` / :meth:`Scenario.from_toml` parse, validate and
  design a scenario file (single-input or ``[plant] kind = "manipulator"``)
  with the CLI's strict rules and messages; a refused file raises
  :class:`ScenarioError` (a ``ValueError``) naming the key path.
- :meth:`Scenario.design` is the dict ``dcarc design --json`` prints.
- :meth:`Scenario.run` returns a :class:`RunResult`: the ``trajectory.csv``
  columns as numpy arrays by name, the ``summary.json`` as a dict, the
  guarantee record, and :meth:`RunResult.to_pandas` when pandas is installed.
- :func:`compare` runs a study file as ``dcarc compare`` does and returns its
  ``results.csv`` and ``summary.csv`` tables (:class:`Table`).

Example::

    import dcarc
    sc = dcarc.load_scenario("examples/first_order_dcarc.toml")
    r = sc.run()
    t, e = r["t"], r["e"]
    print(r.summary["run"]["metrics"]["rms_e_final"], r.guarantee["held"])
"""

from ._dcarc import (
    InternalError,
    RunResult,
    Scenario,
    ScenarioError,
    SimulationError,
    StudyResult,
    Table,
    __version__,
    compare,
    load_scenario,
)

__all__ = [
    "InternalError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "StudyResult",
    "Table",
    "__version__",
    "compare",
    "load_scenario",
]
