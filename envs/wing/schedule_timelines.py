"""What a wing schedule is: the ``WingSchedule`` of robot timelines that every method of
``envs/wing/schedule.py`` returns, the task ids of its leftover cities (``CITY_ID_BASE``), and
``explicit_timelines``, which fills every gap of those timelines with an ``IDLE`` interval
(``KIND_NAMES_EXPLICIT``) that says where the robot is, so that each robot's intervals cover
[0, makespan]: what the exported schedule file holds (docs/formats.md#schedule-file) and what
separation is checked on. ``envs/wing/schedule.py`` re-exports all of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from assemblyzoo.envs.wing.cities import Cities
from assemblyzoo.planners.scheduling.timeline import KIND_NAMES, OVERLAP_EPS, Timeline

CITY_ID_BASE = 100_000  # task id of city c is CITY_ID_BASE + c; a nominal task's id is its hole id
#: Kind of the intervals ``explicit_timelines`` adds, next to timeline.py's TASK .. REPAIR
#: (which holds the kinds the schedulers produce; an idle robot is none of those).
IDLE = 4
KIND_NAMES_EXPLICIT: tuple[str, ...] = (*KIND_NAMES, "idle")


@dataclass(frozen=True, slots=True)
class WingSchedule:
    """A complete wing schedule: nominal and leftover stages, with its metrics (eq. 3.4)."""

    method: str
    timelines: tuple[Timeline, ...]  # per robot
    cities: Cities  # the leftover tasks (task ids CITY_ID_BASE + index)
    repair_time: NDArray[np.float64]  # (R,) s
    leftover_start: float  # s
    efficiency: float
    makespan: float  # s
    stats: dict[str, float] = field(default_factory=dict)


def explicit_timelines(sched: WingSchedule) -> tuple[Timeline, ...]:
    """Each robot's timeline with its gaps filled by ``IDLE`` intervals: [0, makespan] covered.

    Where an idle robot is (DECISION, seed B §3.2.2 Fig. 3.3, §3.2.3, §3.3.1):

    - before its first interval and after its last one (to the schedule's makespan), and
      between its nominal-stage work and the start of the leftover stage: out of the way (NaN
      position, occupying nothing). Fig. 3.3: robots that have finished their partitions "have
      moved out of the way"; leftovers are executed "after the nominal schedule is completed"
      (§3.2.3) and every leftover scheduler here plans each robot entering the cell from that
      instant (pulled-out waits until its first leftover task; the greedy's simulation does not
      count a robot without remaining work as an obstacle). A checker that left such a robot
      standing at its last hole would find conflicts no scheduler planned for.
    - any other gap: where its previous interval was (a robot standing still between two tasks
      stays at its hole; after a pulled-out interval it stays out). The methods here leave no
      such gap; the rule is there so that none can go unstated.
    """
    t_l, makespan = sched.leftover_start, sched.makespan
    out = []
    for t in sched.timelines:
        rows: list[tuple[float, float, float, float, float, int, int]] = []
        cur, here = 0.0, (np.nan, np.nan, 0.0)
        for k in range(len(t)):
            s, e = float(t.start[k]), float(t.end[k])
            if s > cur + OVERLAP_EPS:
                between = cur <= t_l + OVERLAP_EPS and s >= t_l - OVERLAP_EPS
                where = (np.nan, np.nan, 0.0) if k == 0 or between else here
                rows.append((cur, s, *where, IDLE, -1))
            # a NaN x is "out" (timeline.py); its y and radius are not a position
            here = ((np.nan, np.nan, 0.0) if math.isnan(t.x[k])
                    else (float(t.x[k]), float(t.y[k]), float(t.radius[k])))
            rows.append((s, e, *here, int(t.kind[k]), int(t.task[k])))
            cur = max(cur, e)
        if makespan > cur + OVERLAP_EPS:
            rows.append((cur, makespan, np.nan, np.nan, 0.0, IDLE, -1))
        a = np.array(rows, dtype=np.float64).reshape(-1, 7)
        out.append(Timeline(a[:, 0].copy(), a[:, 1].copy(), a[:, 2].copy(), a[:, 3].copy(),
                            a[:, 4].copy(), a[:, 5].astype(np.int8), a[:, 6].astype(np.int64)))
    return tuple(out)
