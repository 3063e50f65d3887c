"""Two-stage execution of the wing cell (seed B §3.2.3, §3.3).

Nominal stage: fair partitions, axial sequencing with offset starts (§3.2); a failing robot
finishes the hole in progress, is pulled out for its repair and returns to where its nominal
schedule would have been, skipping the holes in between (§3.2.3). Leftover stage: the skipped
holes and the holes relegated from the overlap region become cities, scheduled on extended
partitions (§3.3.1, planners/scheduling/leftover.py) and re-balanced by the market optimiser
(§3.3.2), starting once every robot has finished the nominal stage; no failures occur in the
leftover stage (§3.4.2).

Where the re-balancing work comes from (``PlanParams.relegation``, issue 25), by name:

- ``"middle-spar"`` (default): seed B Fig. 3.8, "the middle spar ... offers regions where all
  the robots are able to service tasks in the workload re-balancing stage", and §3.3.1's
  extended parts, "the l_t,i part of r_b,i's partition, and the l*_t,i part of r_t,i": a
  chordwise band between the two robots of each pair. The middle spar is relegated and the
  band of each case (it and the skipped cities near it) is each robot's extended part,
  serviced first; envs/wing/middle_spar.py holds the pieces and their measurements.
- ``"spanwise-band"``: the reading before issue 25, a band of ``overlap_width`` ft on the
  boundary between pairs i and i + 1, shared by r_t,i and r_b,i+1 (decisions below).

Measured with ``assemblyzoo bench two-stage --cases 100 --alternatives`` (5 COAs x 100, ch4-1,
seed 0; the table is in docs/decisions.md#wing-cell): with the buyer's margin test and the
alpha d_ee clearance (planners/scheduling/market.py) the middle spar gives two-stage
98.40 +- 0.88 % (min 94.78), greedy 88.77 +- 3.42 % (min 78.3), 39.2 cities and 360 leftover
holes per case; the spanwise band 98.26 +- 0.90 % (min 94.81), greedy 91.86 +- 2.63 %
(min 82.4), 21.6 cities and 159 holes (thesis Table 3.2: 98.5 +- 0.92 %, min 93.1; greedy
85.0 +- 4.27 %, min 72.4; §3.4.1 about 45 cities, §3.4.2 "40 cities versus 400 holes"). The
middle spar is closer on five of Table 3.2's six figures and on the cities.

DECISIONS where seed B is silent (see also docs/decisions.md#wing-cell), for the spanwise band:

- The overlap region between pairs i and i + 1 is the band of ``overlap_width`` ft centred on
  their boundary in the fair partitions of the whole COA. Its bottom-side holes extend the
  l_t,i+1 part of r_b,i+1's partition back over it, its top-side holes the l*_t,i part of
  r_t,i's partition forward over it (§3.3.1), where that robot reaches them (condition (i)).
- Relegated: ``overlap_fraction`` of the holes of each extended part over the band that a
  robot of the other pair reaches too (so the market can move them across pairs) and that lie
  at least ``side_gap`` ft from the line between the two sides, taken as evenly spaced blocks
  of ``max_city_holes`` consecutive holes of one element, so that each block is one compact
  city. Measured before issue 25 (``bench two-stage``, ch4-1, 20 cases per COA, old margin
  test): holes spread evenly one by one make cities of radius up to 2.4 ft that no schedule
  keeps alpha d_ee from; without the side gap the two extended parts over the band (r_t,i's
  and r_b,i+1's) meet at the middle spar and the start needs repair in nearly every case. Band
  and gap at fraction 0.25 (two-stage / no optimisation): 6 ft 98.0 / 96.8 %, 8 ft 97.9 /
  96.3 %, 10 ft 97.7 / 95.9 %; gap 2.0 ft 97.0 / 94.8 %, 2.5 ft as 8 ft, 3.0 ft 97.8 / 96.4 %.
  The fraction (100 cases per COA): 0: 97.93 +- 1.06 %, min 93.23 %, no optimisation
  97.32 %; 0.15: 97.85 / 92.90 / 96.62 %; 0.25: 97.85 +- 1.04 %, min 93.60 %, 96.36 %; 0.35:
  97.43 / 93.10 / 95.33 %; 0.5: 96.75 / 90.84 / 94.22 %; 0.25 is its default.
- The nominal partitions are the fair partitions of the holes left after relegation, on the
  sides of the whole COA (so that relegating a block never moves a hole out of its side's
  reach); the extended partition of a hole is its nominal partition, or for a relegated hole
  the extended part over the band that holds it. Skipped holes in the band stay with the
  robot that skipped them (measured: giving them to the band's extended parts lowered the
  two-stage efficiency from 97.8 % to 97.6 % without relegation).

With nothing relegated (``overlap_fraction=0``) both readings give the same plan.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing import middle_spar as ms
from assemblyzoo.envs.wing.cities import Cities, make_cities
from assemblyzoo.envs.wing.middle_spar import BAND_SPLITS, pair_boundaries
from assemblyzoo.envs.wing.types import FailureInstance, WingCell
from assemblyzoo.errors import ScenarioError
from assemblyzoo.planners.scheduling.offset import OffsetSchedule, offset_schedule
from assemblyzoo.planners.scheduling.partition import fair_partition
from assemblyzoo.planners.scheduling.readings import (
    RELEGATIONS,
    check_market_readings,
)
from assemblyzoo.planners.scheduling.timeline import REPAIR, WAIT, Timeline

#: ft: relegated holes further apart than this (about two hole pitches) are in different cities
RELEGATED_RUN_GAP = 0.25


#: ``overlap_fraction`` when none is given, per relegation (module docstring)
DEFAULT_FRACTION: dict[str, float] = {"middle-spar": 1.0, "spanwise-band": 0.25}


@dataclass(frozen=True, slots=True)
class PlanParams:
    """Parameters of the two-stage scheduler where seed B leaves a choice.

    ``relegation`` picks the overlap region whose holes are left to the leftover stage
    (module docstring): ``"middle-spar"`` (seed B Fig. 3.8, §3.3.1's chordwise extended parts)
    or ``"spanwise-band"`` (the band on the pair boundary, as before issue 25).
    ``overlap_fraction`` None means ``DEFAULT_FRACTION[relegation]``; ``overlap_width`` and
    ``side_gap`` apply to the spanwise band only. ``margin_test`` and ``clearance`` are the
    readings of Alg. 1 the market optimiser uses (planners/scheduling/market.py).
    """

    overlap_width: float = 8.0  # ft, w > alpha d_ee (§3.3.1)
    # share of the overlap region's relegation candidates relegated to the leftover stage
    overlap_fraction: float | None = None
    # ft: only overlap holes at least this far (in y) from the line between the sides are
    # relegated, so the two extended parts over a band keep alpha d_ee apart
    side_gap: float = 2.5
    max_city_holes: int = 16
    bin_width: float = 0.5  # ft, slice width of the side split (partition.side_split)
    axial_bin: float = 2.0  # ft, slice of the axial sweep finished element by element
    relegation: str = "middle-spar"
    margin_test: str = "buyer"  # market.MARGIN_TESTS
    clearance: str = "alpha-d-ee"  # market.CLEARANCES
    band_split: str = "equal-time"  # middle_spar.BAND_SPLITS
    band_width: float = 4.0  # ft, the chordwise band w around the middle spar (§3.3.1)

    def __post_init__(self) -> None:
        if self.relegation not in RELEGATIONS:
            raise ValueError(f"relegation must be one of {RELEGATIONS}, got {self.relegation!r}")
        if self.overlap_fraction is None:
            object.__setattr__(self, "overlap_fraction", DEFAULT_FRACTION[self.relegation])
        if not 0.0 <= self.fraction <= 1.0:
            raise ValueError(f"overlap_fraction must be in [0, 1], got {self.overlap_fraction}")
        if self.overlap_width < 0 or self.side_gap < 0 or self.band_width < 0:
            raise ValueError("overlap_width, side_gap and band_width must be >= 0 ft")
        if self.band_split not in BAND_SPLITS:
            raise ValueError(f"band_split must be one of {BAND_SPLITS}, got {self.band_split!r}")
        check_market_readings(self.margin_test, self.clearance)

    @property
    def fraction(self) -> float:
        """``overlap_fraction`` as resolved (never None after construction)."""
        assert self.overlap_fraction is not None
        return float(self.overlap_fraction)


@dataclass(frozen=True, slots=True)
class NominalPlan:
    """Everything of the two-stage method that does not depend on the failures."""

    cell: WingCell
    params: PlanParams
    relegated: NDArray[np.bool_]  # (n,) hole left to the leftover stage
    extended_labels: NDArray[np.int64]  # (n,) robot of each hole's extended partition
    offset: OffsetSchedule  # nominal sequences (indices into the cell's holes)
    leftover_start_x: NDArray[np.float64]  # (R,) ft, where each robot starts its leftover sweep
    #: the relegated middle spar's cities as hole groups (``middle_spar.band_blocks``, the
    #: same in every case); () unless the middle spar is relegated
    band_blocks: tuple[NDArray[np.int64], ...]


@dataclass(frozen=True, slots=True)
class NominalExecution:
    """The nominal stage under one failure instance."""

    timelines: tuple[Timeline, ...]  # task intervals carry hole ids as task ids
    skipped_runs: tuple[tuple[int, NDArray[np.int64]], ...]  # (robot, holes skipped in a failure)
    repair_time: NDArray[np.float64]  # (R,) s
    end: float  # s, when the last robot leaves the nominal stage


def overlap_owners(cell: WingCell, whole: NDArray[np.int64], ability: NDArray[np.bool_],
                   width: float) -> NDArray[np.int64]:
    """(n,) robot whose extended partition holds each hole of an overlap region, -1 elsewhere.

    Seed B §3.3.1: the overlap region between pairs i and i + 1 (the band of ``width`` ft
    centred on their boundary in ``whole``, the fair partitions of the whole COA) extends the
    l*_t,i part of r_t,i's partition (its top-side holes) and the l_t,i+1 part of r_b,i+1's
    partition (its bottom-side holes); a hole that robot cannot reach stays outside (-1).
    """
    out = np.full(cell.n_holes, -1, dtype=np.int64)
    idx = np.arange(cell.n_holes)
    for i, xb in enumerate(pair_boundaries(cell, whole)):
        own = np.where(whole % 2 == 0, 2 * (i + 1), 2 * i + 1)
        inside = (np.abs(cell.x - xb) <= width / 2) & ability[own, idx] & (out < 0)
        out[inside] = own[inside]
    return out


def _evenly_spaced_blocks(cell: WingCell, holes: NDArray[np.int64], fraction: float,
                          block: int) -> NDArray[np.int64]:
    """About ``fraction`` of ``holes`` as blocks of up to ``block`` consecutive holes of one
    element (the order cities are cut in), the blocks evenly spaced over all of them."""
    if len(holes) == 0:
        return np.empty(0, np.int64)
    holes = holes[np.lexsort((cell.y[holes], cell.x[holes], cell.element[holes]))]
    cuts = np.flatnonzero(cell.element[holes][1:] != cell.element[holes][:-1]) + 1
    blocks = [b for piece in np.split(holes, cuts)
              for b in np.array_split(piece, -(-len(piece) // block))]
    n_keep = int(round(fraction * len(blocks)))
    pick = np.unique(np.linspace(0, len(blocks) - 1, n_keep).round().astype(int)) \
        if n_keep else np.empty(0, int)
    return np.concatenate([blocks[i] for i in pick]) if len(pick) else np.empty(0, np.int64)


def _side_distance(cell: WingCell, whole: NDArray[np.int64]) -> NDArray[np.float64]:
    """(n,) ft: |y - y_mid(x)| with y_mid the mean of the two sides' nearest holes' y."""
    out = np.zeros(cell.n_holes)
    for x in np.unique(cell.x):
        at = cell.x == x
        lo, hi = at & (whole % 2 == 0), at & (whole % 2 == 1)
        if lo.any() and hi.any():
            mid = 0.5 * (cell.y[lo].max() + cell.y[hi].min())
            out[at] = np.abs(cell.y[at] - mid)
    return out


def check_every_robot_has_holes(cell: WingCell, labels: NDArray[np.int64],
                                ability: NDArray[np.bool_]) -> None:
    """Every robot gets holes of the fair partitions ``labels`` (seed B §3.3.2: a partition
    per robot; the pair boundaries and the offset schedule need them); else a
    ``ScenarioError`` naming the pair and its robots."""
    for pair in range(cell.n_pairs):
        robots = cell.robots[2 * pair:2 * pair + 2]
        empty = [r.name for k, r in enumerate(robots, 2 * pair) if not np.any(labels == k)]
        if empty:
            why = ("its robots reach no hole" if not ability[2 * pair:2 * pair + 2].any()
                   else "the other pairs' partitions take every hole it reaches")
            raise ScenarioError(f"robot pair {pair} ({robots[0].name}, {robots[1].name}): "
                                f"{' and '.join(empty)} get no holes ({why}); move the bases "
                                f"within reach of the holes, or drop the pair")


def _spanwise_relegation(cell: WingCell, whole: NDArray[np.int64], ability: NDArray[np.bool_],
                         params: PlanParams) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """(relegated, extended owner) of the spanwise band reading (module docstring)."""
    region = overlap_owners(cell, whole, ability, params.overlap_width)
    pair_of_robot = np.array([r.pair for r in cell.robots])
    relegated = np.zeros(cell.n_holes, dtype=bool)
    far = _side_distance(cell, whole) >= params.side_gap
    for own in range(cell.n_robots):
        band = np.flatnonzero((region == own) & far)
        pair = own // 2
        other = pair + 1 if own % 2 else pair - 1  # the pair across the overlap region
        shared = ability[pair_of_robot == other][:, band].any(0)
        relegated[_evenly_spaced_blocks(cell, band[shared], params.fraction,
                                        params.max_city_holes)] = True
    return relegated, region


def nominal_plan(cell: WingCell, params: PlanParams | None = None) -> NominalPlan:
    """Partitions, relegated overlap holes and the offset nominal schedule of ``cell``."""
    params = params or PlanParams()
    ability = cell.ability()
    spar = params.relegation == "middle-spar"
    # partition.side_split's sides wherever they are in reach (every COA), else moved into it
    sides = ms.sides_in_reach(cell, np.arange(cell.n_holes), ability, params.bin_width)
    whole = fair_partition(cell.x, cell.y, cell.service_time, cell.n_pairs,
                           params.bin_width, ability, bottom=sides)
    check_every_robot_has_holes(cell, whole, ability)
    if spar:
        relegated = ms.middle_spar_relegation(cell, whole, ability, params.fraction,
                                              _spar_blocks(params.max_city_holes))
    else:
        relegated, region = _spanwise_relegation(cell, whole, ability, params)
    keep = np.flatnonzero(~relegated)
    spar = spar and bool(relegated.any())
    labels = _nominal_labels(cell, keep, whole, ability, params, spar)
    off = offset_schedule(cell.x[keep], cell.y[keep], cell.service_time[keep], labels,
                          cell.n_pairs, cell.alpha, cell.d_ee,
                          element=cell.element[keep], axial_bin=params.axial_bin)
    sequences = tuple(keep[s] for s in off.sequences)
    offset = OffsetSchedule(sequences, off.phi, off.l_t, off.l_t_star, off.t_t, off.t_t_star,
                            off.min_separation)
    start_x = np.array([cell.x[s[0]] for s in sequences])
    extended = np.empty(cell.n_holes, dtype=np.int64)
    extended[keep] = labels
    if spar:
        owners, cuts = ms.plan_band_owners(cell, whole, ability, relegated, start_x)
        extended[relegated] = owners[relegated]
        start_x[1::2] = cuts  # the leftover offset x_s,i of the failure-free band
    elif relegated.any():
        extended[relegated] = region[relegated]
    blocks = tuple(ms.band_blocks(cell, relegated, params.max_city_holes)) if spar else ()
    return NominalPlan(cell, params, relegated, extended, offset, start_x, blocks)


def _spar_blocks(block: int) -> ms.Pick:
    """``_evenly_spaced_blocks`` of ``block`` holes, as ``middle_spar_relegation`` picks."""
    return lambda cell, holes, fraction: _evenly_spaced_blocks(cell, holes, fraction, block)


def _nominal_labels(cell: WingCell, keep: NDArray[np.int64], whole: NDArray[np.int64],
                    ability: NDArray[np.bool_], params: PlanParams, spar: bool
                    ) -> NDArray[np.int64]:
    """Fair partitions of the holes ``keep`` (module docstring): on the sides of the whole
    COA, or with the middle spar relegated (``spar``) on their own sides in reach, the axial
    cuts rebalanced (envs/wing/middle_spar.py)."""
    sides = ms.sides_in_reach(cell, keep, ability, params.bin_width) if spar \
        else whole[keep] % 2 == 0
    labels = fair_partition(cell.x[keep], cell.y[keep], cell.service_time[keep], cell.n_pairs,
                            params.bin_width, ability[:, keep], bottom=sides)
    return ms.rebalance_cuts(cell, keep, labels, ability) if spar else labels


def execute_nominal(plan: NominalPlan, failures: FailureInstance) -> NominalExecution:
    """Seed B §3.2.3: run the nominal schedule under ``failures``."""
    cell = plan.cell
    timelines, runs, repair = [], [], np.zeros(cell.n_robots)
    for r, seq in enumerate(plan.offset.sequences):
        d = cell.service_time[seq]
        end = np.cumsum(d)
        start = end - d
        done = np.ones(len(seq), dtype=bool)
        extra: list[tuple[float, float, int]] = []  # (start, end, kind) of repairs and waits
        t_fail = failures.first[r]
        for rep in failures.repairs[r]:
            j = int(np.searchsorted(end, t_fail, side="right"))  # hole in progress
            if j >= len(seq) - 1:
                break  # no failure before the last hole is done
            out_at = float(end[j])
            back = out_at + float(rep)
            q = int(np.searchsorted(start, back - 1e-9))  # first hole not yet due
            extra.append((out_at, back, REPAIR))
            repair[r] += float(rep)
            done[j + 1:q] = False
            runs.append((r, seq[j + 1:q]))
            if q >= len(seq):
                break
            if start[q] > back:
                extra.append((back, float(start[q]), WAIT))
            t_fail = float(start[q]) + failures.recurrence[r]
        timelines.append(_merge(cell, seq[done], start[done], end[done], extra))
    end_all = max(t.finish for t in timelines)
    return NominalExecution(tuple(timelines), tuple(runs), repair, end_all)


def _merge(cell: WingCell, holes: NDArray[np.int64], start: NDArray[np.float64],
           end: NDArray[np.float64], extra: list[tuple[float, float, int]]) -> Timeline:
    """Task intervals of ``holes`` plus pulled-out intervals (NaN position), sorted by start."""
    n, k = len(holes), len(extra)
    s = np.concatenate((start, np.array([e[0] for e in extra], np.float64)))
    e = np.concatenate((end, np.array([e[1] for e in extra], np.float64)))
    nan = np.full(k, np.nan)
    x = np.concatenate((cell.x[holes], nan))
    y = np.concatenate((cell.y[holes], nan))
    kind = np.concatenate((np.zeros(n, np.int8), np.array([e[2] for e in extra], np.int8)))
    task = np.concatenate((cell.hole_id[holes], np.full(k, -1, np.int64)))
    o = np.argsort(s, kind="stable")
    return Timeline(s[o], e[o], x[o], y[o], np.zeros(n + k), kind[o], task[o])


def _skipped_runs(plan: NominalPlan, skipped_runs: tuple[tuple[int, NDArray[np.int64]], ...]
                  ) -> list[tuple[int, NDArray[np.int64]]]:
    """The runs skipped in each failure, cut where the extended partition changes."""
    labels = plan.extended_labels
    runs = []
    for _, run in skipped_runs:
        run = np.asarray(run, np.int64)
        cuts = np.flatnonzero(labels[run][1:] != labels[run][:-1]) + 1
        runs += [(int(labels[p[0]]), p) for p in np.split(run, cuts) if len(p)]
    return runs


def leftover_cities(plan: NominalPlan, skipped_runs: tuple[tuple[int, NDArray[np.int64]], ...]
                    ) -> Cities:
    """Cities of one case, each owned by the robot whose extended partition holds it (§3.3.1):
    the runs skipped in each failure, cut where the extended partition changes and split per
    rib or spar (§6.2.1, ``make_cities``), and the relegated overlap holes.

    Middle spar (``relegation="middle-spar"``): the relegated holes as spar-bay blocks, and
    the band of the case (those and the skipped cities near the spar) given to the robots as
    their extended parts (``Cities.extended``; envs/wing/middle_spar.py). Spanwise band: the
    relegated holes grouped by extended partition and structural element."""
    runs = _skipped_runs(plan, skipped_runs)
    if plan.params.relegation == "middle-spar" and plan.relegated.any():
        return _with_band(plan, runs)
    cell, labels = plan.cell, plan.extended_labels
    rel = np.flatnonzero(plan.relegated)
    for r in range(cell.n_robots):
        mine = rel[labels[rel] == r]
        mine = mine[np.lexsort((cell.y[mine], cell.x[mine], cell.element[mine]))]
        gaps = np.hypot(np.diff(cell.x[mine]), np.diff(cell.y[mine])) > RELEGATED_RUN_GAP
        runs += [(r, p) for p in np.split(mine, np.flatnonzero(gaps) + 1) if len(p)]
    return make_cities(cell, runs, plan.params.max_city_holes)


def _with_band(plan: NominalPlan, runs: list[tuple[int, NDArray[np.int64]]]) -> Cities:
    """``leftover_cities`` of the middle-spar reading (its docstring)."""
    cell, params = plan.cell, plan.params
    blocks = plan.band_blocks
    band_runs = [(int(plan.extended_labels[b[0]]), b) for b in blocks]
    cities = make_cities(cell, runs + band_runs, params.max_city_holes,
                         extended=[False] * len(runs) + [True] * len(band_runs))
    assert cities.extended is not None
    able = cities.ability(cell)
    band = ms.in_band(cell, plan.relegated, cities, cities.extended, able, params.band_width)
    plan_pair = np.array([plan.extended_labels[h[0]] // 2 for h in cities.holes], np.int64)
    got = ms.band_owners(cell, plan_pair, cities, band, able, params.band_split)
    owner = cities.owner.copy()
    if got is not None:  # else no cut in reach: the plan's extended partitions
        owner[got[0]] = got[1]
    return dataclasses.replace(cities, owner=owner, extended=band)
