"""Type stubs of the Rust extension ``dcarc._dcarc`` (re-exported by ``dcarc``)."""

import os
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from ._design import DesignReport

__version__: str

class ScenarioError(ValueError):
    """A scenario was refused: the same strict validation and message as the CLI."""

    key_path: str | None
    """Dotted key path of the offending field (``controller.k``), or None for the whole document."""
    value: str | None
    """The offending value as written, or None when not known."""
    rule: str | None
    """The rule the value breaks, in words, or None when not known."""
    snippet: str | None
    """The line of the file holding the field, with a caret, or None."""
    kind: Literal["parse", "field", "wrong_kind", "other"] | None
    """What was refused: the syntax or schema, a field's rule, or the kind of file."""
    argument: str | None
    """For ``Controller(**kwargs)`` / ``ArmController(**kwargs)``: the argument at fault."""

class SimulationError(RuntimeError):
    """A run stopped early (diverged, integrator failure, step budget) or could not start."""

    result: RunResult | None
    """The rows and summary up to where the run got; None when it could not start."""

class InternalError(RuntimeError):
    """A Rust panic stopped at the boundary (a bug in dcarc; please report it)."""

class RunResult:
    """The trajectory of a run (the columns of ``trajectory.csv``) and its ``summary.json``."""

    @property
    def columns(self) -> list[str]:
        """The column names, in the order of ``trajectory.csv``."""
    @property
    def n_rows(self) -> int:
        """The number of logged rows."""
    def array(self, name: str) -> npt.NDArray[np.float64]:
        """The column ``name`` as a read-only 1-D float64 array (KeyError if absent)."""
    def __getitem__(self, name: str) -> npt.NDArray[np.float64]: ...
    def __contains__(self, name: str) -> bool: ...
    @property
    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` the CLI writes for this run (a fresh dict)."""
    @property
    def guarantee(self) -> dict[str, Any]:
        """``summary["guarantee"]``: theorem, covered (and why not), envelope excess, verdict."""
    @property
    def status(self) -> str:
        """``summary["status"]``: ``"completed"`` for a returned result."""
    def summary_json(self) -> str:
        """The ``summary.json`` text, compact."""
    def to_pandas(self) -> Any:
        """The trajectory as a ``pandas.DataFrame`` (ImportError without pandas)."""

class Scenario:
    """A validated, designed scenario (single-input or manipulator)."""

    @staticmethod
    def from_toml(text: str, base_dir: str | os.PathLike[str] | None = None) -> Scenario:
        """Parses, validates and designs a scenario from its TOML text.

        ``base_dir``: where relative URDF paths resolve (default: the current directory).
        """
    @property
    def name(self) -> str:
        """The scenario's ``name``."""
    @property
    def kind(self) -> Literal["single_input", "manipulator"]:
        """Which kind of plant the scenario describes."""
    def design(self) -> DesignReport:
        """The design report (typed; ``.to_dict()`` is the JSON ``dcarc design --json`` prints)."""
    def run(self) -> RunResult:
        """Simulates as ``dcarc run`` does (SimulationError if the run stops early)."""
    def controller(self) -> Controller | ArmController:
        """The scenario's designed controller for your own loop (a new one per call).

        Its ``step`` is the core's sampled-data step, the function the simulator's
        sampled loop calls: fed the same measurements it returns the same inputs bit
        for bit. ValueError for ``pid`` and ``dcarc_backstepping``.
        """
    def reference(
        self, t: float
    ) -> npt.NDArray[np.float64] | tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The reference at ``t``: ``[y_d, y_d', …, y_d^(n)]`` (single-input) or ``(q_d, dq_d, ddq_d)``."""

_Vec = float | npt.ArrayLike

class Controller:
    """A single-input ARC-family controller (first-order §2–§4, normal form §4.2).

    ``law``: ``arc``, ``dcarc``, ``drc``, ``ac`` or ``dcac``. Build it with
    ``scenario.controller()`` or from keyword arguments named as the scenario keys
    (``order``, ``regressor`` — catalogue terms or a callable ``phi(x)`` —,
    ``theta_min``, ``theta_max``, ``delta``, ``x0``, ``sample_period``, ``t_end``,
    ``reference`` and every ``[controller]`` key). A refused argument raises
    :class:`ScenarioError` with ``.argument``.
    """

    def __init__(self, **kwargs: Any) -> None: ...
    def step(
        self, t: float, x: _Vec, y_d: npt.ArrayLike, phi_d: npt.ArrayLike | None = None, dt: float | None = None
    ) -> float:
        """One sampled-data step: u = α_f + α_s1 + α_s2 ((6)/(11)/(33), (12)/(34), (15)/(16)/(36)),
        then θ̂ ← clamp(θ̂ + T_s Γ τ) and x_c ← x_c + T_s ẋ_c. Returns u; terms in :attr:`terms`.

        ``x``: measured [x_1 … x_n] (a float for n = 1); ``y_d``: [y_d, y_d', …, y_d^(n)].
        NaN/Inf inputs report a fault (``terms["status"]``) and leave the state unchanged.
        """
    def evaluate(
        self,
        t: float,
        x: _Vec,
        y_d: npt.ArrayLike,
        theta_hat: npt.ArrayLike | None = None,
        x_c: npt.ArrayLike | None = None,
        phi_d: npt.ArrayLike | None = None,
    ) -> float:
        """The continuous-time law at the current (or given) θ̂, x_c, without changing the state.

        ``terms["theta_hat_dot"]`` = Proj(Γτ) ((3)–(4)) and ``terms["x_c_dot"]`` ((24)).
        """
    @property
    def terms(self) -> dict[str, Any]:
        """Every term of the last step: u, alpha, alpha_f, alpha_s1, alpha_s2, xi, k_s1, delta_phi, h,
        e, phi, tau, theta_hat_dot, x_c_dot, status."""
    def reset(
        self, x0: _Vec | None = None, y_d0: _Vec | None = None, theta_hat0: npt.ArrayLike | None = None
    ) -> None:
        """Restarts: θ̂(0) clamped into the box, x_c(0) from (27), fault count zeroed."""
    @property
    def theta_hat(self) -> npt.NDArray[np.float64]:
        """θ̂ (a copy)."""
    @property
    def x_c(self) -> npt.NDArray[np.float64]:
        """The compensator state x_c of (24) (a copy)."""
    @property
    def theta_box(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(θ_min, θ_max)."""
    @property
    def faults(self) -> int:
        """Faulted steps since the start or the last reset."""
    @property
    def order(self) -> int:
        """n."""
    @property
    def num_params(self) -> int:
        """p."""
    @property
    def law(self) -> str:
        """``"arc"``, ``"dcarc"``, ``"drc"``, ``"ac"`` or ``"dcac"``."""
    @property
    def sample_period(self) -> float | None:
        """T_s of :meth:`step` (None for a continuous-time scenario)."""
    @property
    def k_s1(self) -> float:
        """The linear gain k_s1 of (12)/(34) the design chose."""

class ArmController:
    """A manipulator controller: one of the eight arm laws (R3)–(R10) over the URDF regressor.

    Build it with ``scenario.controller()`` or from keyword arguments named as the
    scenario keys (``urdf`` relative to ``base_dir``, ``law``, ``lambda_``, ``k_s``,
    ``gamma``, ``epsilon``, ``zeta``, ``box_relative`` …, ``sample_period``, ``t_end``,
    ``reference``).
    """

    def __init__(self, base_dir: str | os.PathLike[str] | None = None, **kwargs: Any) -> None: ...
    def step(
        self,
        t: float,
        q: npt.ArrayLike,
        dq: npt.ArrayLike,
        q_d: npt.ArrayLike,
        dq_d: npt.ArrayLike,
        ddq_d: npt.ArrayLike,
        y_d: npt.ArrayLike | None = None,
        dt: float | None = None,
    ) -> npt.NDArray[np.float64]:
        """One sampled-data step of the law; returns τ (n). ``y_d``: an optional tabulated n × p Y_d."""
    def evaluate(
        self,
        t: float,
        q: npt.ArrayLike,
        dq: npt.ArrayLike,
        q_d: npt.ArrayLike,
        dq_d: npt.ArrayLike,
        ddq_d: npt.ArrayLike,
        theta_hat: npt.ArrayLike | None = None,
        y_d: npt.ArrayLike | None = None,
    ) -> npt.NDArray[np.float64]:
        """The continuous-time law without changing the state (``terms["theta_hat_dot"]``)."""
    def desired_regressor(
        self, q_d: npt.ArrayLike, dq_d: npt.ArrayLike, ddq_d: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """Y_d = Y(q_d, q̇_d, q̇_d, q̈_d) (R4), n × p: what an off-line table stores."""
    @property
    def terms(self) -> dict[str, Any]:
        """tau, tau_law, tau_model, tau_ks, tau_kn, tau_s2, tau_pd, tau_dcal, e, de, s, h, adapt,
        theta_hat_dot (arrays), k_n (float), status."""
    def reset(self, theta_hat0: npt.ArrayLike | None = None) -> None:
        """Restarts: θ̂(0), last τ and fault count."""
    @property
    def theta_hat(self) -> npt.NDArray[np.float64]:
        """θ̂ (a copy)."""
    @property
    def param_names(self) -> list[str]:
        """The parameters' names in θ's order (``link1.m`` …)."""
    @property
    def faults(self) -> int:
        """Faulted steps since the start or the last reset."""
    @property
    def joints(self) -> int:
        """n."""
    @property
    def num_params(self) -> int:
        """p."""
    @property
    def law(self) -> str:
        """The law's scenario name."""
    @property
    def sample_period(self) -> float | None:
        """T_s of :meth:`step` (None for a continuous-time scenario)."""

class Table:
    """A study table (``results.csv``, ``summary.csv``) by column name."""

    @property
    def columns(self) -> list[str]:
        """The column names, in the order of the CLI's CSV file."""
    @property
    def n_rows(self) -> int:
        """The number of rows."""
    def __getitem__(self, name: str) -> npt.NDArray[np.float64] | list[str]:
        """A numeric column as a read-only float64 array, a text column as a list of str."""
    def __contains__(self, name: str) -> bool: ...
    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (ImportError without pandas)."""

class StudyResult:
    """The tables of a study run by :func:`compare`."""

    @property
    def results(self) -> Table:
        """``results.csv``: one row per run."""
    @property
    def summary(self) -> Table:
        """``summary.csv``: mean and std of every metric per controller × condition."""
    @property
    def name(self) -> str:
        """The study's ``name``."""

def compare(study_path: str | os.PathLike[str], threads: int | None = None) -> StudyResult:
    """Runs a study file as ``dcarc compare`` does; returns its tables (no files written)."""

def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Reads, validates and designs a scenario file (URDF paths relative to its directory)."""
