"""The mock wing of seed B §3.4 (Fig. 3.8) and its conditions of assembly (COA 1-5).

docs/wing-cell.md#geometry: 15 ribs at 2 ft spacing (rib k at x = 2(k - 1) ft); front spar on y = 0,
rear spar on y = c(x), middle spar on y = c(x)/2, with the chord c tapering linearly from rib 1 to
rib 15 and c_k = n_k * 1.25 in; rib k's holes at y = c_k (j + 0.5) / n_k; each spar has 19 holes per
bay, evenly spaced in x. Service time (travel included): 30 - 0.5 (k - 1) s on rib k, and a spar
bay between ribs k and k + 1 takes rib k's time. Total 57 640 s for the full wing.
"""

from __future__ import annotations

import numpy as np

from assemblyzoo.columns import DEFAULT_TOOL_LAYOUT, TOOL_LAYOUTS
from assemblyzoo.envs.wing.types import Robot, WingCell

RIB_HOLES: tuple[int, ...] = (109, 107, 105, 101, 99, 95, 93, 91, 87, 85, 83, 79, 77, 73, 71)
N_RIBS = len(RIB_HOLES)
RIB_SPACING = 2.0  # ft
SPAR_HOLES_PER_BAY = 19  # 266 = 14 x 19 per spar
SPARS: tuple[str, ...] = ("front", "middle", "rear")
HOLE_PITCH_IN = 1.25  # rib hole pitch (in): c_k = n_k * 1.25 in

#: Robot layout (docs/wing-cell.md#robots): bases at x = 7 and 21 ft, 3 ft outside the nearest spar.
BASE_X: tuple[float, ...] = (7.0, 21.0)
BASE_STANDOFF = 3.0  # ft outside the front / rear spar
REACH = 12.7  # ft: the IRB-120's 0.58 m at 15 % scale

#: Tools by structural element (the ``element`` tool layout; indices into types.TOOLS):
#: front spar 7/16, rear spar 3/8, middle spar 5/16, odd ribs 1/4, even ribs 3/8.
#: Every robot's reach then holds at least three tool types.
SPAR_TOOL = {"front": 0, "rear": 1, "middle": 2}
RIB_TOOL = {1: 3, 0: 1}  # keyed by k % 2

#: Tool layouts (seed B Fig. 5.3 colours the wing by tool, but the figure is not in the text;
#: §5.5.1's "each task requires only one tool" hints at large tool zones),
#: docs/wing-cell.md#tool-layouts:
#: - ``element``: per structural element (``SPAR_TOOL``, ``RIB_TOOL``);
#: - ``bands``: four spanwise bands of equal width, 7/16 at the root to 1/4 at the tip;
#: - ``work``: four spanwise bands of equal drilling work (service time), root to tip.
#: A hole on a band edge belongs to the outer band; cities are split where the tool changes.
#: (The names live in ``assemblyzoo.columns``, which the CLI reads without importing envs.)
#: DECISION: the default layout is the one whose Table 5.4 baseline distribution is closest
#: to the thesis's (min / mean / max 40.2 / 58.4 / 78.6 % on ch5-1, 34.0 / 55.7 / 76.7 % on
#: ch5-2): the sum over both profiles of |ours - thesis| over min, mean and max, measured with
#: ``assemblyzoo bench spia --profile P --cases 1000 --tool-layout L`` (seed 0, relegation
#: 0.25): element 93.6 points (baseline means 40.5 / 40.5 %), bands 22.5 (54.9 / 57.5 %),
#: work 21.1 (55.2 / 57.8 %). Per element, a failure's skipped run crosses elements, so most
#: leftover cities need a tool change (16.5 per case in the baseline against 8.6 with work).
N_TOOL_BANDS = 4

#: Conditions of assembly (DECISION, docs/wing-cell.md#conditions-of-assembly): the components
#: missing in each COA, as element names. COA 2 misses one rib inside a pair's region, as seed B
#: footnote 3 has it ("a rib missing from this COA, causing the robots to move toward each
#: other, leading to long wait times" for the greedy): rib05 (x = 8 ft, inside pair 1's
#: 0-12 ft). Measured (``bench two-stage --cases 100 --coas 2``, defaults): the greedy's COA 2
#: mean is 87.5 % against COA 1's 92.7 % without rib05; without rib03 (x = 4 ft) 93.4 %, and
#: without rib07 (x = 12 ft, on the pair boundary, the choice before issue 25) 90.0 %, where the
#: missing rib helps the greedy. Each further COA misses more (they keep rib07).
COA_MISSING: dict[int, tuple[str, ...]] = {
    1: (),
    2: ("rib05",),
    3: ("rib07", "rib11"),
    4: ("rib04", "rib07", "rib11", "rear_b13"),
    5: ("rib04", "rib07", "rib11", "rib14", "rear_b12", "rear_b13", "front_b02"),
}


def rib_x(k: int) -> float:
    """x (ft) of rib k, k = 1..15."""
    return RIB_SPACING * (k - 1)


def chord_at_rib(k: int) -> float:
    """c_k (ft) = n_k * 1.25 in."""
    return RIB_HOLES[k - 1] * HOLE_PITCH_IN / 12.0


def chord(x: np.ndarray | float) -> np.ndarray:
    """c(x) (ft): linear from c_1 at rib 1 to c_15 at rib 15."""
    c1, c15 = chord_at_rib(1), chord_at_rib(N_RIBS)
    return c1 + (c15 - c1) * (np.asarray(x, dtype=float) / rib_x(N_RIBS))


def rib_service_time(k: int) -> float:
    """Service time per hole (s) on rib k: 30 s on rib 1, 0.5 s less on each next rib."""
    return 30.0 - 0.5 * (k - 1)


def element_names() -> tuple[str, ...]:
    ribs = [f"rib{k:02d}" for k in range(1, N_RIBS + 1)]
    bays = [f"{s}_b{k:02d}" for s in SPARS for k in range(1, N_RIBS)]
    return tuple(ribs + bays)


def default_robots() -> tuple[Robot, ...]:
    """r_b1, r_t1, r_b2, r_t2 (seed B §3.3.2 order), bases per docs/wing-cell.md#robots."""
    robots = []
    for pair, bx in enumerate(BASE_X):
        robots.append(Robot(f"r_b{pair + 1}", (bx, -BASE_STANDOFF), REACH, "bottom", pair))
        top_y = float(chord(bx)) + BASE_STANDOFF
        robots.append(Robot(f"r_t{pair + 1}", (bx, top_y), REACH, "top", pair))
    return tuple(robots)


def band_tools(x: np.ndarray, service_time: np.ndarray, layout: str,
               n_bands: int = N_TOOL_BANDS) -> np.ndarray:
    """Tool index of every hole under the spanwise ``layout`` (``bands`` or ``work``), band
    0 at the root (smallest x). Holes at one x share a band."""
    x = np.asarray(x, dtype=float)
    if layout == "bands":
        lo, hi = float(x.min()), float(x.max())
        edges = lo + (hi - lo) * np.arange(1, n_bands) / n_bands
    elif layout == "work":
        xs = np.unique(x)
        work = np.cumsum([float(np.sum(service_time[x == v])) for v in xs])
        # the band edge sits at the first x whose cumulative work reaches the quantile
        edges = np.array([xs[int(np.searchsorted(work, q * work[-1]))]
                          for q in np.arange(1, n_bands) / n_bands])
        edges = edges + 1e-9  # the hole at the quantile closes its band
    else:
        raise ValueError(f"tool layout must be one of {TOOL_LAYOUTS}, got {layout!r}")
    return np.searchsorted(edges, x, side="right").astype(np.int64)


def _full_wing_holes(tool_layout: str = DEFAULT_TOOL_LAYOUT) -> dict[str, np.ndarray]:
    names = element_names()
    index = {n: i for i, n in enumerate(names)}
    xs, ys, ts, tools, elems = [], [], [], [], []
    for k in range(1, N_RIBS + 1):
        n = RIB_HOLES[k - 1]
        j = np.arange(n)
        xs.append(np.full(n, rib_x(k)))
        ys.append(chord_at_rib(k) * (j + 0.5) / n)
        ts.append(np.full(n, rib_service_time(k)))
        tools.append(np.full(n, RIB_TOOL[k % 2]))
        elems.append(np.full(n, index[f"rib{k:02d}"]))
    for s in SPARS:
        for k in range(1, N_RIBS):
            j = np.arange(SPAR_HOLES_PER_BAY)
            x = rib_x(k) + RIB_SPACING * (j + 0.5) / SPAR_HOLES_PER_BAY
            y = {"front": 0.0 * x, "middle": chord(x) / 2.0, "rear": chord(x)}[s]
            xs.append(x)
            ys.append(y)
            ts.append(np.full(SPAR_HOLES_PER_BAY, rib_service_time(k)))
            tools.append(np.full(SPAR_HOLES_PER_BAY, SPAR_TOOL[s]))
            elems.append(np.full(SPAR_HOLES_PER_BAY, index[f"{s}_b{k:02d}"]))
    holes = {
        "x": np.concatenate(xs),
        "y": np.concatenate(ys),
        "service_time": np.concatenate(ts),
        "tool": np.concatenate(tools).astype(np.int64),
        "element": np.concatenate(elems).astype(np.int64),
    }
    if tool_layout != "element":
        holes["tool"] = band_tools(holes["x"], holes["service_time"], tool_layout)
    return holes


def wing_cell(coa: int = 1, tool_layout: str = DEFAULT_TOOL_LAYOUT) -> WingCell:
    """The mock wing of seed B Fig. 3.8 in condition of assembly ``coa`` (1..5), its holes'
    tools laid out per ``tool_layout`` (``TOOL_LAYOUTS``) on the full wing."""
    if coa not in COA_MISSING:
        raise ValueError(f"coa must be one of {sorted(COA_MISSING)}, got {coa!r}")
    if tool_layout not in TOOL_LAYOUTS:
        raise ValueError(f"tool layout must be one of {TOOL_LAYOUTS}, got {tool_layout!r}")
    holes = _full_wing_holes(tool_layout)
    names = element_names()
    missing = {names.index(m) for m in COA_MISSING[coa]}
    keep = ~np.isin(holes["element"], sorted(missing))
    ids = np.arange(len(holes["x"]), dtype=np.int64)
    return WingCell(
        hole_id=ids[keep],
        x=holes["x"][keep],
        y=holes["y"][keep],
        service_time=holes["service_time"][keep],
        tool=holes["tool"][keep],
        element=holes["element"][keep],
        element_names=names,
        robots=default_robots(),
        name=f"wing-coa{coa}",
        tool_layout=tool_layout,
    )
