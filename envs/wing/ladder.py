"""The size ladder: leftover problems from seed B's mock wing up to where exact search runs out.

A rung is a cell on which Ch. 5's leftover cases are drawn (seed B §5.5.1, Table 5.1's
profiles), named in one place (``RUNGS``) and taken by every command and environment that
takes leftover cases (``--rung R``, or a generated wing ``--rung pairs=P[,density=D]``;
docs/wing-cell.md#size-ladder):

- ``S``: the mock wing itself (seed B's cell, ``spia_case.generate_case``), 4 robots, about
  36 leftover tasks: CP-SAT proves the optimum in seconds;
- ``M``, ``L``, ``XL``: generated wings (``large_cell``, the mock wing's layout repeated along
  the span, constant section) of 4, 8 and 20 robot pairs — 8, 16 and 40 robots, about 86, 185
  and 475 leftover tasks. DECISION (seed B stops at the mock wing): the top rung is the largest
  repeat of the mock wing's pair on which the one-step rollout still finishes a case in well
  under a minute on one core: 31 s of CPU per case at 20 pairs, 16 s at 16 (base id 7, ch5-1
  case 0, a215cb2); at 24 pairs no offset satisfies Constraint 1 of seed B §3.2.2 (the top
  robots' l_t = 2.68 ft <= alpha d_ee), so the generated wing has no nominal schedule there.

A rung's case ``seed`` is drawn as on the mock wing (one Generator, failures then start tools),
so ``rung_case("S", p, s)`` is ``generate_case(p, s)``, byte for byte.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from assemblyzoo.envs.wing.large_cell import LargeCellSpec, large_case, large_wing_cell
from assemblyzoo.envs.wing.spia_case import LeftoverCase, generate_case, plan_for
from assemblyzoo.envs.wing.types import WingCell

#: a generated wing's cell name (``LargeCellSpec.name``)
_GENERATED = re.compile(r"^wing-p(\d+)-d([0-9.e+-]+)$")

__all__ = ["RUNGS", "Rung", "case_wing_cell", "cell_of", "parse_rung", "rung_case",
           "rung_wing_cell"]


@dataclass(frozen=True, slots=True)
class Rung:
    """One rung: its name and its cell (``None``: the mock wing, seed B's own cell)."""

    name: str
    cell: LargeCellSpec | None
    robots: int

    @property
    def cell_text(self) -> str:
        """The cell as ``--cell`` spells it (``mock`` for the mock wing)."""
        if self.cell is None:
            return "mock"
        return f"pairs={self.cell.pairs}" + (f",density={self.cell.density:g}"
                                             if self.cell.density != 1.0 else "")


#: The ladder, smallest first (module docstring; README "Size ladder" has the measured sizes).
RUNGS: dict[str, Rung] = {
    "S": Rung("S", None, 4),
    "M": Rung("M", LargeCellSpec(4), 8),
    "L": Rung("L", LargeCellSpec(8), 16),
    "XL": Rung("XL", LargeCellSpec(20), 40),
}


def parse_rung(text: str) -> Rung:
    """A rung name (``S`` .. ``XL``), ``mock``, or a cell spec ``pairs=P[,density=D]`` (the
    named rung of that cell, else a rung of its own named by its spec, ``pairs=3,density=0.5``,
    which this function reads back) -> ``Rung``; ``ValueError`` names what is wrong."""
    key = text.strip()
    if key.upper() in RUNGS:
        return RUNGS[key.upper()]
    if key == "mock":
        return RUNGS["S"]
    if "=" not in key:
        raise ValueError(f"unknown rung {text!r}; choose one of {', '.join(RUNGS)} "
                         "or a cell pairs=P[,density=D]")
    spec = LargeCellSpec.parse(key)
    for rung in RUNGS.values():
        if rung.cell == spec:
            return rung
    own = Rung("", spec, 2 * spec.pairs)
    return Rung(own.cell_text, spec, own.robots)


def cell_of(rung: Rung | str) -> Rung:
    """``rung`` as a ``Rung`` (a name or spec is parsed)."""
    return rung if isinstance(rung, Rung) else parse_rung(rung)


def rung_case(rung: Rung | str, profile: str, seed: int, coa: int = 1) -> LeftoverCase:
    """The leftover case of failure instance ``seed`` under ``profile`` on ``rung``; ``coa``
    (seed B's conditions of assembly) applies to the mock wing only."""
    r = cell_of(rung)
    if r.cell is None:
        return generate_case(profile, seed, coa)
    if coa != 1:
        raise ValueError(f"coa {coa}: conditions of assembly apply to rung S (the mock wing), "
                         f"not {r.name}")
    return large_case(r.cell.pairs, r.cell.density, profile, seed)


def rung_wing_cell(rung: Rung | str, coa: int = 1) -> WingCell:
    """The wing cell of ``rung`` (the mock wing in condition ``coa`` for S)."""
    r = cell_of(rung)
    if r.cell is None:
        return plan_for(coa).cell
    return large_wing_cell(r.cell.pairs, r.cell.density)


def case_wing_cell(case: LeftoverCase) -> WingCell:
    """The wing cell ``case`` was drawn on (by its ``cell_name``: ``wing-coaN`` or a generated
    wing's ``wing-pP-dD``; a case without a name is the mock wing in its ``coa``)."""
    m = _GENERATED.match(case.cell_name)
    if m is None:
        return plan_for(case.coa or 1).cell
    return large_wing_cell(int(m.group(1)), float(m.group(2)))
