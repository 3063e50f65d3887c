"""The figures of ``bench frontier`` (PNG, matplotlib Agg): per rung, one panel per profile,
mean eq. 5.3 efficiency (seed B §5.3) against median ms per case on a log axis, every method a
labelled point and the Pareto front (``frontier_stats.pareto_set``) as a step line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: colours per method kind (the report's palette, ``training/report/figures.py``)
KIND_COLOURS = {"baseline": "#7f7f7f", "fixed": "#bbbbbb", "sbs": "#1f77b4", "vbs": "#2ca02c",
                "rollout": "#ff7f0e", "policy": "#9467bd", "cpsat": "#d62728",
                "cpsat-hinted": "#8c564b"}


def kind_of(name: str) -> str:
    """The kind of a method name of ``leftover_methods.methods_for``."""
    for prefix, kind in (("fixed-", "fixed"), ("rollout", "rollout"), ("policy:", "policy"),
                         ("cpsat-hinted@", "cpsat-hinted"), ("cpsat@", "cpsat")):
        if name.startswith(prefix):
            return kind
    return name


def plot_frontiers(result: dict[str, Any], folder: str | Path) -> list[str]:
    """``frontier_<rung>.png`` in ``folder`` for every rung of ``result`` (``run_benchmark``'s
    dict); the paths written."""
    from assemblyzoo.training.report.figures import _plt, _save

    plt = _plt()
    out = []
    for rung, by_profile in result["rungs"].items():
        fig, axes = plt.subplots(1, len(by_profile), figsize=(7.5 * len(by_profile), 5.5),
                                 dpi=110, squeeze=False)
        for ax, (profile, block) in zip(axes[0], by_profile.items(), strict=True):
            _panel(ax, f"rung {rung}, {profile}", block)
        out.append(str(_save(fig, Path(folder) / f"frontier_{rung}.png")))
    return out


def _panel(ax: Any, title: str, block: dict[str, Any]) -> None:
    methods = block["methods"]
    for name, m in methods.items():
        kind = kind_of(name)
        fixed = kind == "fixed"
        ax.scatter(max(m["ms_per_case_median"], 1e-3), 100 * m["efficiency_mean"],
                   s=12 if fixed else 30, color=KIND_COLOURS.get(kind, "k"), zorder=3,
                   edgecolors="none" if fixed else "k", linewidths=0.4)
        ax.annotate(name.removeprefix("fixed-") if fixed else name,
                    (max(m["ms_per_case_median"], 1e-3), 100 * m["efficiency_mean"]),
                    xytext=(3, 3), textcoords="offset points", fontsize=5 if fixed else 7,
                    color="#888888" if fixed else "k")
    front = sorted((methods[k]["ms_per_case_median"], 100 * methods[k]["efficiency_mean"])
                   for k in block["pareto"])
    if front:
        xs, ys = zip(*front, strict=True)
        ax.step([max(x, 1e-3) for x in xs], ys, where="post", color="#d62728", lw=1.2,
                alpha=0.8, label="Pareto front")
        ax.legend(fontsize=7, loc="lower right")
    ax.set_xscale("log")
    ax.set_xlabel("ms per case (median, one core, log)")
    ax.set_ylabel("eq. 5.3 efficiency of the leftover stage (%, mean)")
    ax.set_title(f"{title}: {block['cases']} cases, {block['tasks_mean']:.0f} tasks mean "
                 f"(grey: fixed heuristic ids)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
