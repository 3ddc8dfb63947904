"""The design report of a scenario as a typed object (:meth:`Scenario.design`).

The numbers are the ones ``dcarc design --json`` prints, computed by the same
Rust code; this module only gives them names an IDE can complete. The whole
report stays available with :meth:`DesignReport.to_dict` and ``report["key"]``.
"""

from __future__ import annotations

import copy
import math
from typing import Any, NamedTuple

__all__ = ["Condition", "DesignReport"]


class Condition(NamedTuple):
    """One design condition, ``lhs`` against ``rhs`` (e.g. (12) ``k_s1 ≥ k``,
    (34), (R10) ``λ_min(K_s) > 2μ/λ_Λ²``)."""

    name: str
    """The condition in words, with its equation number."""
    param: str | None
    """The scenario key to change when it fails (``k_s``, ``e_max`` …)."""
    lhs: float
    rhs: float
    holds: bool


def _num(v: Any) -> float:
    """A JSON number, with null (a NaN or infinity in the JSON) as NaN."""
    return math.nan if v is None else float(v)


class DesignReport:
    """What the design of a scenario guarantees, before any run.

    Single-input scenarios: the core's report for Theorems 1–3 (λ_V of (38),
    the final bound on |e_1|, the conditions (12)/(34)/(55), the error system
    (28)–(30), δ_φ of (23)), the vouched constants checked and the warnings.
    Manipulators: the report of Theorems R-A/R-C with the sampled k_m, k_M, ζ
    of (R8), the split b_i and the gains.
    """

    def __init__(self, kind: str, report: dict[str, Any]):
        self._kind = kind
        self._d = report

    # -- common to both kinds ---------------------------------------------
    @property
    def kind(self) -> str:
        """``"single_input"`` or ``"manipulator"``."""
        return self._kind

    @property
    def conditions(self) -> list[Condition]:
        """Every design condition, in the order the design checks them."""
        raw = self._d["report"]["conditions"] if self._kind == "manipulator" else self._d["conditions"]
        return [
            Condition(c["name"], c.get("param"), _num(c["lhs"]), _num(c["rhs"]), bool(c["holds"]))
            for c in raw
        ]

    @property
    def holds(self) -> bool:
        """True when every design condition holds."""
        return all(c.holds for c in self.conditions)

    @property
    def predicted_final_error(self) -> float:
        """The predicted final bound: |e_1(∞)| ≤ √(ε/λ_V)·… (single-input,
        ``predicted_final_e1``) or ‖e(∞)‖ (manipulator, ``predicted_final_e``);
        NaN without a guarantee."""
        key = "predicted_final_e" if self._kind == "manipulator" else "predicted_final_e1"
        return _num(self._d.get(key))

    @property
    def theorem(self) -> str | None:
        """The manipulator theorem whose bound applies (``"R-A"``, ``"R-C"``);
        None for single-input reports (their theorem is in the run's guarantee)."""
        return self._d.get("theorem") if self._kind == "manipulator" else None

    @property
    def warnings(self) -> list[dict[str, str]]:
        """Doubtful settings, each ``{"field": key path, "message": why}``
        (single-input reports)."""
        return list(self._d.get("warnings", []))

    # -- single-input -------------------------------------------------------
    @property
    def lambda_v(self) -> float:
        """λ_V, the exponential rate of the transient bound (38) (single-input; NaN otherwise)."""
        return _num(self._d.get("lambda_v"))

    @property
    def k_s1(self) -> float:
        """The linear gain k_s1 of (12)/(34) (single-input; NaN otherwise)."""
        return _num(self._d.get("k_s1"))

    # -- the whole report -----------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The whole report as a new dict: the JSON ``dcarc design --json`` prints."""
        return copy.deepcopy(self._d)

    def __getitem__(self, key: str) -> Any:
        return self._d[key]

    def __contains__(self, key: str) -> bool:
        return key in self._d

    def keys(self):
        """The report's top-level keys."""
        return self._d.keys()

    def __repr__(self) -> str:
        failed = [c.name for c in self.conditions if not c.holds]
        head = f"<dcarc.DesignReport {self._kind}"
        if self.theorem:
            head += f" theorem={self.theorem}"
        head += f" predicted_final_error={self.predicted_final_error:.3g}"
        head += " conditions hold" if not failed else f" FAILED: {'; '.join(failed)}"
        return head + ">"
