"""The single best heuristic (SBS) of a set of training cases, in one place (issue 26 item 1).

The SBS is the heuristic id with the highest mean eq. 5.3 efficiency over the training cases
(seed B §5.4.2, Table 5.6 "Single Top Heuristic"); ties go to the lowest id (``np.argmax``).
Every command that plays, reports or bases something on the SBS goes through
:meth:`SingleBest.of` (the efficiencies of dataset cases: ``training/single_best.py``), so the
same training cases give the same id everywhere, and each stores the record in its JSON and
policy files (docs/formats.md#single-best-heuristic).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS


def best_heuristic(efficiencies: NDArray[np.float64]) -> int:
    """The id of the column of ``efficiencies`` (cases x heuristics) with the highest mean;
    the lowest id among equal means (seed B §5.4.2)."""
    eff = np.asarray(efficiencies, dtype=np.float64)
    if eff.ndim != 2 or eff.shape[0] == 0 or eff.shape[1] == 0:
        raise ValueError(f"efficiencies must be (cases, heuristics) with cases >= 1, got "
                         f"shape {eff.shape}")
    return int(np.argmax(eff.mean(axis=0)))


@dataclass(frozen=True)
class SingleBest:
    """The SBS of ``n_cases`` training cases and what it was chosen on.

    ``seed`` is the dataset seed (case c is failure instance ``case_seed(seed, c)``,
    ``training/datasets/spia_dataset.py``) and ``first_case`` the index of the first case; both
    None when the cases came from a file that does not name them. ``mean_efficiencies`` holds
    each heuristic's mean eq. 5.3 efficiency over the cases."""

    heuristic: int
    profile: str
    seed: int | None
    first_case: int | None
    n_cases: int
    mean_efficiencies: tuple[float, ...]
    rung: str = "S"  # the size-ladder rung of the cases (envs/wing/ladder.py; S: the mock wing)

    @staticmethod
    def of(efficiencies: NDArray[np.float64], profile: str, seed: int | None,
           first_case: int | None, rung: str = "S") -> SingleBest:
        """The SBS of the efficiency table of the cases (rows: cases, in order)."""
        eff = np.asarray(efficiencies, dtype=np.float64)
        k = best_heuristic(eff)
        return SingleBest(k, profile, seed, first_case, int(eff.shape[0]),
                          tuple(float(v) for v in eff.mean(axis=0)), rung)

    @property
    def mean_efficiency(self) -> float:
        """The SBS's own mean efficiency over the training cases."""
        return self.mean_efficiencies[self.heuristic]

    def cases_text(self) -> str:
        """Which cases, in words: ``ch5-1 cases 200..399 of dataset seed 0``."""
        if self.first_case is None:
            where = f"{self.n_cases} cases"
        else:
            where = f"cases {self.first_case}..{self.first_case + self.n_cases - 1}"
        seed = "" if self.seed is None else f" of dataset seed {self.seed}"
        rung = "" if self.rung == "S" else f" on rung {self.rung}"
        return f"{self.profile} {where}{seed}{rung}"

    def describe(self) -> str:
        """One line: the id and why (``SBS = id 9: best mean eq. 5.3 efficiency ...``)."""
        return (f"SBS = id {self.heuristic}: best mean eq. 5.3 efficiency "
                f"({100 * self.mean_efficiency:.1f} %) of the {len(self.mean_efficiencies)} "
                f"heuristics over {self.cases_text()}")

    def to_dict(self) -> dict[str, Any]:
        return {"heuristic": self.heuristic, "profile": self.profile, "seed": self.seed,
                "first_case": self.first_case, "n_cases": self.n_cases,
                "mean_efficiencies": list(self.mean_efficiencies), "rung": self.rung}

    @staticmethod
    def from_dict(doc: Any, where: str = "sbs") -> SingleBest:
        """The record of :meth:`to_dict`; ``ValueError`` naming the field (``where``.key)."""
        if not isinstance(doc, dict):
            raise ValueError(f"{where}: expected an object")
        keys = {"heuristic", "profile", "seed", "first_case", "n_cases", "mean_efficiencies"}
        if set(doc) - {"rung"} != keys:  # records before the size ladder have no rung (S)
            raise ValueError(f"{where}: needs exactly the keys {', '.join(sorted(keys))} "
                             "(and optionally rung)")
        means = doc["mean_efficiencies"]
        if not isinstance(means, list) or not 0 < len(means) <= N_HEURISTICS or not all(
                _number(v) for v in means):
            raise ValueError(f"{where}.mean_efficiencies: 1..{N_HEURISTICS} finite numbers")
        if not _int(doc["heuristic"]) or not 0 <= doc["heuristic"] < len(means):
            raise ValueError(f"{where}.heuristic: an id in 0..{len(means) - 1}")
        if not _int(doc["n_cases"]) or doc["n_cases"] < 1:
            raise ValueError(f"{where}.n_cases: an integer >= 1")
        for key in ("seed", "first_case"):
            if doc[key] is not None and (not _int(doc[key]) or doc[key] < 0):
                raise ValueError(f"{where}.{key}: null or an integer >= 0")
        if not isinstance(doc["profile"], str):
            raise ValueError(f"{where}.profile: a string")
        rung = doc.get("rung", "S")
        if not isinstance(rung, str) or not rung:
            raise ValueError(f"{where}.rung: a rung name")
        return SingleBest(doc["heuristic"], doc["profile"], doc["seed"], doc["first_case"],
                          doc["n_cases"], tuple(float(v) for v in means), rung)


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and bool(np.isfinite(v))
