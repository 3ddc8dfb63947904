"""dcarc: adaptive robust control (ARC) and desired compensation ARC (DCARC),
after Bin Yao, from Python.

The same Rust code as the ``dcarc`` command-line tool (no re-implementation):

- :func:`load_scenario` / :meth:`Scenario.from_toml` parse, validate and
  design a scenario file (single-input or ``[plant] kind = "manipulator"``)
  with the CLI's strict rules and messages; a refused file raises
  :class:`ScenarioError` (a ``ValueError``) naming the key path.
- :meth:`Scenario.design` is a :class:`DesignReport` (conditions, predicted
  bounds, theorem; ``.to_dict()`` is the JSON ``dcarc design --json`` prints).
- :meth:`Scenario.run` returns a :class:`RunResult`: the ``trajectory.csv``
  columns as numpy arrays by name, the ``summary.json`` as a dict, the
  guarantee record, and :meth:`RunResult.to_pandas` when pandas is installed.
- :meth:`Scenario.controller` (or :class:`Controller` / :class:`ArmController`
  built from keyword arguments) gives the scenario's controller for your own
  loop: ``step(t, x, y_d) -> u`` (``step(t, q, dq, q_d, dq_d, ddq_d) -> tau``)
  is the core's sampled-data step, the function the simulator and firmware
  call, with every term in ``.terms``; :meth:`Scenario.reference` gives the
  reference the simulator uses.
- :func:`compare` runs a study file as ``dcarc compare`` does and returns its
  ``results.csv`` and ``summary.csv`` tables (:class:`Table`).

Example::

    import dcarc
    sc = dcarc.load_scenario("examples/first_order_dcarc.toml")
    r = sc.run()
    t, e = r["t"], r["e"]
    print(r.summary["run"]["metrics"]["rms_e_final"], r.guarantee["held"])
"""

from ._design import Condition, DesignReport
from ._dcarc import (
    ArmController,
    Controller,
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
    "Condition",
    "DesignReport",
    "ArmController",
    "Controller",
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
