"""The report's figures (PNG, matplotlib Agg): efficiency distributions, a Gantt chart and a
Fig. 3.6-like top view of one case, and a MuJoCo picture of the cell.

Times on the Gantt chart are minutes from the start of the leftover stage; positions on the
top view are full-scale ft (span x, chord y), as in every planner (docs/wing-cell.md#units).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from assemblyzoo.envs.wing.types import TOOLS, WingCell
from assemblyzoo.planners.scheduling.timeline import TASK, TOOL_CHANGE, WAIT, Timeline
from assemblyzoo.policies.features import efficiency_columns

TOOL_COLOURS = ("#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")  # per TOOLS entry
ROBOT_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf", "#ff7f0e")


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    _plt().close(fig)
    return path


def efficiency_distributions(frame: pd.DataFrame, table: dict[str, Any],
                             test_selector: dict[str, Any], path: Path) -> Path:
    """Box plots of per-case efficiency per method (thesis min / mean / max beside), and the
    mean efficiency of each of the 32 heuristics."""
    plt = _plt()
    eff = frame[efficiency_columns()].to_numpy()
    top = table["methods"]["spia_top"]["heuristic_id"]
    pos = np.asarray(test_selector["test_cases"], dtype=np.int64)  # row positions
    sbs = test_selector["sbs_heuristic"]
    groups = [("baseline (all cases)", frame["baseline_efficiency"].to_numpy(), "baseline"),
              ("SPIA, all 32 heuristics", eff.reshape(-1), "spia_avg"),
              (f"SPIA top, id {top} (all)", eff[:, top], "spia_top"),
              (f"SBS id {sbs} (test)", eff[pos, sbs], None),
              (f"{test_selector['selector']} (test)",
               np.asarray(test_selector["test_selector_efficiency"]), None),
              ("VBS oracle (test)", eff[pos].max(axis=1), None)]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.4), dpi=110,
                                 gridspec_kw={"width_ratios": [1.1, 1]})
    data = [100 * g[1] for g in groups]
    ax.boxplot(data, orientation="horizontal", widths=0.45, showmeans=True,
               meanprops={"marker": "D", "markerfacecolor": "k", "markersize": 4})
    ax.set_yticks(range(1, len(groups) + 1), [g[0] for g in groups], fontsize=8)
    thesis = table.get("thesis") or {}
    for i, g in enumerate(groups, start=1):
        t = thesis.get(g[2]) if g[2] else None
        if t:
            ax.plot([t[0], t[2]], [i + 0.33] * 2, color="#d62728", lw=1.2)
            ax.plot([t[1]], [i + 0.33], marker="^", color="#d62728", ms=6,
                    label="thesis min-mean-max (under its box)" if i == 1 else None)
    ax.invert_yaxis()
    ax.set_xlabel("eq. 5.3 efficiency of the leftover stage (%)")
    ax.set_title("Efficiency per method (box: quartiles, diamond: mean)", fontsize=9)
    if thesis:
        ax.legend(fontsize=7, loc="lower left")
    ax.grid(axis="x", alpha=0.3)
    mean = 100 * eff.mean(axis=0)
    colours = ["#bbbbbb"] * 32
    colours[top] = "#1f77b4"
    thesis_top = thesis.get("top_heuristic_id")
    bx.bar(range(len(mean)), mean, color=colours)
    if thesis_top is not None:
        bx.bar([thesis_top], [mean[thesis_top]], color="none", edgecolor="#d62728", lw=1.5,
               label=f"thesis top M{thesis_top + 1} = id {thesis_top}")
        bx.legend(fontsize=7, loc="lower right")
    lo = max(0.0, float(mean.min()) - 5)
    bx.set_ylim(lo, float(mean.max()) + 2)
    bx.set_xlabel("SPIA heuristic id (M = id + 1)")
    bx.set_ylabel("mean efficiency over all cases (%)")
    bx.set_title(f"Mean efficiency per heuristic (blue: top, id {top})", fontsize=9)
    bx.set_xticks(range(0, 32, 4))
    return _save(fig, path)


def _robot_names(cell: WingCell) -> list[str]:
    return [r.name for r in cell.robots]


def gantt(cell: WingCell, schedules: Sequence[tuple[str, Sequence[Timeline]]],
          tools: np.ndarray, t0: float, path: Path) -> Path:
    """One panel per (title, timelines): task bars coloured by tool, tool changes red, waits
    hatched grey; ``tools`` (n_tasks,) gives each task's tool index."""
    plt = _plt()
    from matplotlib.patches import Patch

    names = _robot_names(cell)
    n = len(schedules)
    fig, axes = plt.subplots(n, 1, figsize=(11, 1.0 + 0.42 * len(names) * n), dpi=110,
                             sharex=True, squeeze=False)
    for ax, (title, timelines) in zip(axes[:, 0], schedules, strict=True):
        for r, tl in enumerate(timelines):
            s, d = (tl.start - t0) / 60.0, (tl.end - tl.start) / 60.0
            styles: tuple[tuple[int, dict[str, str]], ...] = (
                (TASK, {}), (TOOL_CHANGE, {"color": "#d62728"}),
                (WAIT, {"color": "#e0e0e0", "hatch": "///", "edgecolor": "#888888"}))
            for kind, style in styles:
                m = tl.kind == kind
                if not m.any():
                    continue
                if kind == TASK:
                    colours = [TOOL_COLOURS[int(tools[t])] for t in tl.task[m]]
                    ax.barh(r, d[m], left=s[m], height=0.6, color=colours,
                            edgecolor="white", linewidth=0.4)
                else:
                    ax.barh(r, d[m], left=s[m], height=0.6, linewidth=0.4, **style)
        ax.set_yticks(range(len(names)), names, fontsize=8)
        ax.invert_yaxis()
        ax.set_title(title, fontsize=9, loc="left")
        ax.grid(axis="x", alpha=0.3)
    axes[-1, 0].set_xlabel("time from the start of the leftover stage (min)")
    handles = [Patch(color=TOOL_COLOURS[i], label=f"drill, tool {TOOLS[i]} in")
               for i in sorted({int(t) for t in tools})]
    handles += [Patch(color="#d62728", label="tool change (420 s)"),
                Patch(facecolor="#e0e0e0", hatch="///", edgecolor="#888888", label="wait")]
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8,
               bbox_to_anchor=(0.5, 1.0 + 0.02 / n), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return _save(fig, path)


def _assignment(timelines: Sequence[Timeline], n_tasks: int) -> np.ndarray:
    """Robot of every task in a schedule, (n_tasks,)."""
    owner = np.full(n_tasks, -1, dtype=np.int64)
    for r, tl in enumerate(timelines):
        owner[tl.task[tl.kind == TASK]] = r
    return owner


def top_view(cell: WingCell, nominal: Sequence[np.ndarray], city_holes: Sequence[np.ndarray],
             schedules: Sequence[tuple[str, Sequence[Timeline]]], path: Path) -> Path:
    """Fig. 3.6-like allocation: nominal partitions faint, leftover task cities in the colour
    of the robot that drills them; in later panels a ring marks a city re-allocated relative
    to the first panel's schedule."""
    plt = _plt()
    import matplotlib.lines as mlines

    names = _robot_names(cell)
    span = float(cell.x.max() - cell.x.min())
    chord = float(cell.y.max() - cell.y.min())
    n = len(schedules)
    width = min(6.5 * n, 15.0)
    ratio = (chord + 10.0) / (span + 6.0)  # y / x extent of each panel, aspect equal
    fig, axes = plt.subplots(1, n, figsize=(width, width / n * ratio + 1.6), dpi=110,
                             squeeze=False, layout="constrained")
    first = None
    for ax, (title, timelines) in zip(axes[0], schedules, strict=True):
        for r, seq in enumerate(nominal):
            ax.scatter(cell.x[seq], cell.y[seq], s=2, color=ROBOT_COLOURS[r % 10], alpha=0.25,
                       linewidths=0)
        owner = _assignment(timelines, len(city_holes))
        for c, holes in enumerate(city_holes):
            col = ROBOT_COLOURS[owner[c] % 10] if owner[c] >= 0 else "k"
            ax.scatter(cell.x[holes], cell.y[holes], s=9, color=col, linewidths=0)
            if first is not None and owner[c] != first[c]:
                ax.scatter([cell.x[holes].mean()], [cell.y[holes].mean()], s=120,
                           facecolors="none", edgecolors="k", linewidths=1.0)
        for r, robot in enumerate(cell.robots):
            bx, by = robot.base
            ax.plot(bx, by, marker="s", ms=8, color=ROBOT_COLOURS[r % 10], mec="k")
            ax.annotate(names[r], (bx, by), textcoords="offset points",
                        xytext=(0, -13 if robot.side == "bottom" else 7), ha="center",
                        fontsize=7)
            ax.add_patch(plt.Circle((bx, by), robot.reach, fill=False, ls=":", lw=0.6,
                                    color=ROBOT_COLOURS[r % 10], alpha=0.6))
        ax.set_xlim(cell.x.min() - 3, cell.x.max() + 3)
        ax.set_ylim(cell.y.min() - 5, cell.y.max() + 5)
        ax.set_aspect("equal")
        ax.set_xlabel("span x (ft)")
        ax.set_ylabel("chord y (ft)")
        ax.set_title(title, fontsize=9)
        first = owner if first is None else first
    handles = [mlines.Line2D([], [], color=ROBOT_COLOURS[r % 10], marker="o", ls="",
                             label=names[r]) for r in range(len(names))]
    handles.append(mlines.Line2D([], [], color="k", marker="o", mfc="none", ls="", ms=9,
                                 label="re-allocated vs first panel"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 9),
               fontsize=8, frameon=False,
               title="faint dots: nominal partitions; bold dots: leftover task cities in the "
                     "colour of the robot that drills them; squares: bases; dotted: reach",
               title_fontsize=8)
    return _save(fig, path)


def render_cell(path: Path, cell: WingCell | None = None, width: int = 800, height: int = 500
                ) -> Path:
    """The wing cell (default: the mock wing) rendered with MuJoCo (``envs/wing/viewer.py``),
    arms at home."""
    from assemblyzoo.envs.rendering import write_png
    from assemblyzoo.envs.wing.scene import build_wing_scene
    from assemblyzoo.envs.wing.viewer import render

    path.parent.mkdir(parents=True, exist_ok=True)
    scene = build_wing_scene(cell=cell) if cell is not None else None
    write_png(str(path), render(scene=scene, width=width, height=height))
    return path


def learning_curve(curve: Sequence[dict[str, float]], methods: dict[str, Any],
                   path: Path) -> Path:
    """Held-out mean efficiency of the learned policy after each iteration (DAgger's, then
    expert iteration's) and, after an expert iteration, of its expert (the fortified rollout
    over it, docs/wing-cell.md#expert-iteration), with the SBS, VBS and rollout levels as
    horizontal lines."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.2), dpi=110)
    if curve:
        ax.plot([c["iteration"] for c in curve], [100 * c["efficiency_mean"] for c in curve],
                "o-", label="learned")
        experts = [c for c in curve if c.get("expert_efficiency_mean") is not None]
        if experts:
            ax.plot([c["iteration"] for c in experts],
                    [100 * c["expert_efficiency_mean"] for c in experts], "s:",
                    color="#ff7f0e", label="its expert")
        first_expert = next((c["iteration"] for c in curve if c.get("kind") == "expert"), None)
        if first_expert is not None:
            ax.axvline(first_expert - 0.5, color="#bbbbbb", lw=0.8)
    for key, colour in (("sbs", "#7f7f7f"), ("vbs", "#2ca02c"), ("rollout", "#d62728"),
                        ("learned_rl", "#9467bd"), ("optimum", "#000000")):
        m = methods.get(key)
        if m:
            ax.axhline(100 * m["efficiency_mean"], color=colour, ls="--", label=key)
    ax.set_xlabel("iteration (DAgger, then expert iteration)")
    ax.set_ylabel("held-out mean efficiency (%)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
