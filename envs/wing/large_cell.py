"""Generated wings larger than seed B's mock wing (issue 9: "more than 10 robots on a
full-size wing", seed B §6).

A generated wing repeats the mock wing's layout (docs/wing-cell.md#geometry) along the span:
``pairs`` opposing robot pairs, each with 14 ft of span (7 rib spacings of 2 ft), so the wing has
``7 pairs + 1`` ribs and ``14 pairs`` ft of span. DECISIONS (seed B gives no larger wing):

- the section is constant along the span: the mock wing's mean rib (90.3 holes at 1.25 in
  pitch, a 9.4 ft chord), ``density x`` that hole count on every rib, spar bays
  ``round(19 density)`` holes each, 26.5 s per hole (the mock wing's mean). With the mock
  wing's taper over a longer span, the reach-limited fair partitions come out uneven and no
  offset on the grid satisfies Constraint 2 of seed B §3.2.2 (t*_t,i increasing in i) beyond
  two pairs; a constant section gives every pair the same work, so any number of pairs is
  schedulable. Tools follow the mock wing's table (front / middle / rear spar 7/16, 5/16,
  3/8 in; odd ribs 1/4, even ribs 3/8);
- pair i's bases sit at x = 7 + 14 i ft, 3 ft outside the front and rear spars, reach 12.7 ft,
  so every hole lies in some robot's reach (``large_wing_cell`` checks it).

``pairs=2, density=1`` is not the mock wing exactly (no taper) but has its size: 15 ribs,
2 pairs, 2151 holes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from assemblyzoo.envs.wing.failures import sample_failures
from assemblyzoo.envs.wing.geometry import (
    BASE_STANDOFF,
    HOLE_PITCH_IN,
    REACH,
    RIB_HOLES,
    RIB_SPACING,
    RIB_TOOL,
    SPAR_HOLES_PER_BAY,
    SPAR_TOOL,
    SPARS,
)
from assemblyzoo.envs.wing.spia_case import (
    DEFAULT_START_TOOL,
    BaselineResult,
    LeftoverCase,
    baseline_schedule,
    case_from_failures,
    ch5_plan_params,
)
from assemblyzoo.envs.wing.two_stage import NominalPlan, PlanParams, nominal_plan
from assemblyzoo.envs.wing.types import Robot, WingCell
from assemblyzoo.frozen import read_only

RIBS_PER_PAIR = 7  # rib spacings of span per robot pair (14 ft, as the mock wing's)
MEAN_RIB_HOLES = sum(RIB_HOLES) / len(RIB_HOLES)  # 90.3 holes per rib on the mock wing
SERVICE_TIME = 26.5  # s per hole: the mock wing's mean (30 s on rib 1 to 23 s on rib 15)


@dataclass(frozen=True, slots=True)
class LargeCellSpec:
    """A generated wing: ``pairs`` robot pairs (2 pairs robots each) and a hole ``density``."""

    pairs: int
    density: float = 1.0

    def __post_init__(self) -> None:
        if not 1 <= self.pairs <= 64:
            raise ValueError(f"pairs must be in 1..64, got {self.pairs}")
        if not 0.1 <= self.density <= 50:
            raise ValueError(f"density must be in 0.1..50, got {self.density}")

    @property
    def name(self) -> str:
        return f"wing-p{self.pairs}-d{self.density:g}"

    @staticmethod
    def parse(text: str) -> LargeCellSpec:
        """``pairs=P[,density=D]`` -> spec; raises ``ValueError`` naming the bad key."""
        fields: dict[str, str] = {}
        for part in text.split(","):
            key, sep, value = part.partition("=")
            if not sep or key.strip() not in ("pairs", "density"):
                raise ValueError(f"--cell {text!r}: expected 'mock' or 'pairs=P[,density=D]', "
                                 f"got the part {part!r}")
            fields[key.strip()] = value.strip()
        if "pairs" not in fields:
            raise ValueError(f"--cell {text!r}: pairs=P is required")
        try:
            return LargeCellSpec(int(fields["pairs"]), float(fields.get("density", "1")))
        except ValueError as exc:
            raise ValueError(f"--cell {text!r}: {exc}") from None


def large_wing_cell(pairs: int, density: float = 1.0) -> WingCell:
    """The generated wing of ``pairs`` robot pairs and hole ``density`` (module docstring)."""
    spec = LargeCellSpec(pairs, density)
    n_ribs = RIBS_PER_PAIR * spec.pairs + 1
    c_mean = MEAN_RIB_HOLES * HOLE_PITCH_IN / 12.0  # ft

    def chord(x: np.ndarray | float) -> np.ndarray:
        return np.full(np.shape(x), c_mean)

    names = [f"rib{k:02d}" for k in range(1, n_ribs + 1)]
    names += [f"{s}_b{k:02d}" for s in SPARS for k in range(1, n_ribs)]
    xs: list[Any] = []
    ys: list[Any] = []
    ts: list[Any] = []
    tools: list[Any] = []
    elems: list[Any] = []
    for k in range(1, n_ribs + 1):
        x: Any = RIB_SPACING * (k - 1)
        n = max(1, int(round(spec.density * MEAN_RIB_HOLES)))
        j = np.arange(n)
        xs.append(np.full(n, x))
        ys.append(float(chord(x)) * (j + 0.5) / n)
        ts.append(np.full(n, SERVICE_TIME))
        tools.append(np.full(n, RIB_TOOL[k % 2]))
        elems.append(np.full(n, k - 1))
    per_bay = max(1, int(round(spec.density * SPAR_HOLES_PER_BAY)))
    for si, s in enumerate(SPARS):
        for k in range(1, n_ribs):
            j = np.arange(per_bay)
            x = RIB_SPACING * (k - 1) + RIB_SPACING * (j + 0.5) / per_bay
            y = {"front": 0.0 * x, "middle": chord(x) / 2.0, "rear": chord(x)}[s]
            xs.append(x)
            ys.append(y)
            ts.append(np.full(per_bay, SERVICE_TIME))
            tools.append(np.full(per_bay, SPAR_TOOL[s]))
            elems.append(np.full(per_bay, n_ribs + si * (n_ribs - 1) + k - 1))
    robots = []
    for pair in range(spec.pairs):
        bx = 7.0 + 14.0 * pair
        robots.append(Robot(f"r_b{pair + 1}", (bx, -BASE_STANDOFF), REACH, "bottom", pair))
        robots.append(Robot(f"r_t{pair + 1}", (bx, float(chord(bx)) + BASE_STANDOFF), REACH,
                            "top", pair))
    x_all = np.concatenate(xs)
    cell = WingCell(hole_id=np.arange(len(x_all), dtype=np.int64), x=x_all,
                    y=np.concatenate(ys), service_time=np.concatenate(ts),
                    tool=np.concatenate(tools).astype(np.int64),
                    element=np.concatenate(elems).astype(np.int64),
                    element_names=tuple(names), robots=tuple(robots), name=spec.name)
    unreachable = int((~cell.ability().any(axis=0)).sum())
    if unreachable:  # pragma: no cover - the layout above guarantees reach
        raise ValueError(f"{spec.name}: {unreachable} holes outside every robot's reach")
    return cell


def large_plan(pairs: int, density: float = 1.0, params: PlanParams | None = None
               ) -> NominalPlan:
    """The (cached, per process, read-only) Ch. 3 nominal plan of a generated wing with
    ``params`` (default ``PlanParams()``, Ch. 3's)."""
    return _cached_plan(pairs, density, params if params is not None else PlanParams())


@functools.cache
def _cached_plan(pairs: int, density: float, params: PlanParams) -> NominalPlan:
    return read_only(nominal_plan(large_wing_cell(pairs, density), params))


def large_ch5_plan(pairs: int, density: float = 1.0) -> NominalPlan:
    """The plan of a generated wing's Ch. 5 cases: ``spia_case.ch5_plan_params``, as on the
    mock wing."""
    return large_plan(pairs, density, ch5_plan_params())


# --- leftover cases of a generated wing (seed B Ch. 5 on a larger cell) ---------------------


def large_case(pairs: int, density: float, profile: str, seed: int,
               start_tool: str = DEFAULT_START_TOOL) -> LeftoverCase:
    """The leftover case of failure instance ``seed`` on a generated wing, drawn as
    ``spia_case.generate_case`` draws it on the mock wing: one Generator,
    np.random.default_rng(seed), draws the failures and then the start tools, on the Ch. 5
    plan (``large_ch5_plan``)."""
    plan = large_ch5_plan(pairs, density)
    rng = np.random.default_rng(seed)
    failures = sample_failures(profile, plan.cell.n_robots, rng)
    return case_from_failures(plan, failures, profile, seed, start_tool, rng)[0]


def baseline_on_plan(plan: NominalPlan, case: LeftoverCase) -> BaselineResult:
    """``spia_case.baseline_schedule`` on a generated wing's ``plan``."""
    return baseline_schedule(case, plan)
