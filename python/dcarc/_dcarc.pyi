"""Type stubs of the Rust extension ``dcarc._dcarc`` (re-exported by ``dcarc``)."""

import os
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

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
    def design(self) -> dict[str, Any]:
        """The design report: the JSON ``dcarc design --json`` prints."""
    def run(self) -> RunResult:
        """Simulates as ``dcarc run`` does (SimulationError if the run stops early)."""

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
