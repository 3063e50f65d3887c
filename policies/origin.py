"""Where a policy file came from (issue 26 item 3, docs/formats.md#policy-provenance).

Every policy file (selector JSON, per-decision JSON, SB3 zip) records the training cases it
was fitted on (failure profile set, size rung, dataset seed, first case and count), the SBS of
those cases (:class:`~assemblyzoo.policies.single_best.SingleBest`) and the package version and
commit that wrote it. ``evaluate`` compares the record with the env it drives
(:meth:`PolicyOrigin.mismatch`) and refuses a mismatch unless told otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from assemblyzoo.policies.single_best import SingleBest

#: the size rung of the mock wing of seed B; a field, so that a size ladder can name others
MOCK_RUNG = "S"
#: the keys of the ``training`` object this module reads and writes
TRAINING_KEYS = ("profile", "rung", "seed", "first_case", "n_cases", "sbs", "data")


@dataclass(frozen=True)
class PolicyOrigin:
    """The training cases and the code of one policy file; None where a file does not say.

    ``profile`` may name several sets (``"ch5-1,ch5-2"``: a selector fitted on a dataset of
    both); ``package`` is the ``{"version", "commit"}`` of ``assemblyzoo.provenance``."""

    profile: str | None
    rung: str | None = MOCK_RUNG
    seed: int | None = None
    first_case: int | None = None
    n_cases: int | None = None
    sbs: SingleBest | None = None
    data: str | None = None
    package: dict[str, Any] | None = None

    def training_dict(self) -> dict[str, Any]:
        """The file's ``training`` object (``data`` only when a dataset file was read)."""
        doc: dict[str, Any] = {"profile": self.profile, "rung": self.rung, "seed": self.seed,
                               "first_case": self.first_case, "n_cases": self.n_cases,
                               "sbs": None if self.sbs is None else self.sbs.to_dict()}
        if self.data is not None:
            doc["data"] = self.data
        return doc

    @staticmethod
    def from_training(training: Any, package: Any = None, where: str = "training"
                      ) -> PolicyOrigin:
        """The origin of a file's ``training`` object and ``assemblyzoo`` stamp; a missing key
        reads as None (older files); a value of the wrong type is a ``ValueError`` naming it."""
        t = training if isinstance(training, dict) else {}
        for key in ("seed", "first_case", "n_cases"):
            v = t.get(key)
            if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 0):
                raise ValueError(f"{where}.{key}: null or an integer >= 0, got {v!r}")
        for key in ("profile", "rung", "data"):
            if t.get(key) is not None and not isinstance(t[key], str):
                raise ValueError(f"{where}.{key}: null or a string, got {t[key]!r}")
        sbs = None if t.get("sbs") is None else SingleBest.from_dict(t["sbs"], f"{where}.sbs")
        return PolicyOrigin(t.get("profile"), t.get("rung"), t.get("seed"),
                            t.get("first_case"), t.get("n_cases"), sbs, t.get("data"),
                            package if isinstance(package, dict) else None)

    def profiles(self) -> tuple[str, ...]:
        """The failure profile sets it was trained on (none when unknown)."""
        return tuple(p for p in (self.profile or "").split(",") if p)

    def mismatch(self, profile: str | None, rung: str | None = MOCK_RUNG) -> str | None:
        """Why this policy does not belong on an env of ``profile`` and ``rung`` (None when
        it does or the file does not say)."""
        if profile is not None and self.profiles() and profile not in self.profiles():
            return f"it was trained on {self.profile} cases, the env draws {profile} cases"
        if rung is not None and self.rung is not None and rung != self.rung:
            return f"it was trained on size rung {self.rung}, the env is rung {rung}"
        return None

    def describe(self) -> str:
        """One line: ``trained on ch5-1 cases 200..399 of dataset seed 0 (rung S), SBS = id
        9, assemblyzoo 0.1.0 abc1234``."""
        if self.first_case is not None and self.n_cases:
            cases = f"cases {self.first_case}..{self.first_case + self.n_cases - 1}"
        else:
            cases = f"{self.n_cases} cases" if self.n_cases else "cases"
        seed = "" if self.seed is None else f" of seed {self.seed}"
        text = f"trained on {self.profile or '(profile unknown)'} {cases}{seed}"
        text += f" (rung {self.rung})" if self.rung else ""
        if self.sbs is not None:
            text += f", SBS = id {self.sbs.heuristic}"
        if self.package:
            commit = self.package.get("commit")
            text += f", assemblyzoo {self.package.get('version')}" + (
                f" {str(commit)[:12]}" if commit else "")
        return text
