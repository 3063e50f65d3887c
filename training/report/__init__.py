"""Reports of the main job (issue 9): ``report.md`` and ``report.html`` with PNG figures.

``write_report(result, frame, out)`` draws the figures of a main-job result into
``out/figures/`` and writes both documents; ``bench_tables(paths)`` finds other benchmarks'
JSON results (``assemblyzoo bench NAME --json FILE``) and formats them with their own bench
module, so ``assemblyzoo report --from runs/...`` shows them beside the main job.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from assemblyzoo.training.report import sections
from assemblyzoo.training.report.document import to_html, to_markdown

#: benchmark name in a JSON result -> (bench module, its formatting function)
FORMATTERS: dict[str, tuple[str, str]] = {
    "two-stage": ("assemblyzoo.training.experiments.two_stage_bench", "format_table"),
    "spia": ("assemblyzoo.training.experiments.spia_bench", "format_table"),
    "per-decision": ("assemblyzoo.training.experiments.per_decision_bench", "format_table"),
    "selection": ("assemblyzoo.training.experiments.selection_bench", "format_tables"),
    "mobility": ("assemblyzoo.training.experiments.mobility_bench", "format_table"),
    "chair": ("assemblyzoo.training.experiments.chair_bench", "format_table"),
    "scaling": ("assemblyzoo.training.experiments.scaling_bench", "format_table"),
    "scale": ("assemblyzoo.training.experiments.scale_bench", "format_table"),
}
TITLE = "assemblyzoo main job: heuristic selection for SPIA (seed B Ch. 5)"


def bench_tables(paths: Sequence[str | Path]) -> list[tuple[str, str]]:
    """(file, table text) of every benchmark JSON under ``paths`` (files or folders), sorted by
    path; files that are not benchmark results are skipped, and a result its bench can no
    longer format (another version's keys) gets a line saying so instead of its table."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files += sorted(p.rglob("*.json"))
        elif p.is_file():
            files.append(p)
        else:
            raise FileNotFoundError(f"--from {p}: no such file or folder")
    out = []
    for f in sorted(set(files)):
        try:
            data = json.loads(f.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            continue
        if not isinstance(data, dict) or data.get("benchmark") not in FORMATTERS:
            continue
        module, fn = FORMATTERS[data["benchmark"]]
        try:
            text = getattr(importlib.import_module(module), fn)(data)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            # an older version's result: say so in the report rather than lose the report
            text = (f"(not shown: {type(exc).__name__}: {exc}; the file is from another "
                    f"version of the bench, rerun 'assemblyzoo bench {data['benchmark']}')")
        out.append((str(f), text))
    return out


def draw_figures(result: dict[str, Any], frame: pd.DataFrame, figures: Path,
                 render: bool = True) -> str | None:
    """Every figure of the report; returns the cell picture's path, None if not rendered (the
    reason goes to ``result["render_error"]``)."""
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.training.report import figures as fig

    ex = result["example"]
    sel = result["selection"]
    fig.efficiency_distributions(frame, result["table_5_4"],
                                 {**ex, "sbs_heuristic": sel["sbs_heuristic"]},
                                 figures / "efficiency.png")
    plan, case, base = example_case(result["config"]["cell"], result["config"]["profile"],
                                    ex["seed"])
    chosen = spia(case.problem, ex["heuristic_id"])
    k = ex["heuristic_id"]
    panels = [(f"baseline: efficiency {100 * base.efficiency:.1f} %, "
               f"{int(base.tool_changes.sum())} tool changes, makespan "
               f"{base.makespan.max() / 60:.0f} min", base.timelines),
              (f"SPIA heuristic id {k} (M{k + 1}, chosen by {ex['selector']}): efficiency "
               f"{100 * ex['chosen_efficiency']:.1f} %, {int(chosen.tool_changes.sum())} tool "
               f"changes, makespan {chosen.makespan.max() / 60:.0f} min", chosen.timelines)]
    fig.gantt(plan.cell, panels, case.problem.cities.tool, case.problem.t0, figures / "gantt.png")
    short = [(p[0].split(":")[0], p[1]) for p in panels]
    fig.top_view(plan.cell, plan.offset.sequences, case.cities.holes, short,
                 figures / "allocation.png")
    if not render:
        result["render_error"] = "rendering was turned off (--no-render)"
        return None
    from assemblyzoo.envs.rendering import RenderError

    try:
        mock = result["config"]["cell"] == "mock"
        return str(fig.render_cell(figures / "cell.png", None if mock else plan.cell))
    except RenderError as exc:  # no GL backend here: the report says so instead
        result["render_error"] = str(exc)
        return None


def example_case(cell: str, profile: str, seed: int) -> tuple[Any, Any, Any]:
    """(nominal plan, leftover case, baseline result) of failure seed ``seed`` on ``cell``."""
    if cell == "mock":
        from assemblyzoo.envs.wing.spia_case import baseline_schedule, generate_case, plan_for

        case = generate_case(profile, seed)
        return (plan_for(case.coa, case.tool_layout, case.plan_params), case,
                baseline_schedule(case))
    from assemblyzoo.envs.wing.large_cell import (
        LargeCellSpec,
        baseline_on_plan,
        large_case,
        large_ch5_plan,
    )

    spec = LargeCellSpec.parse(cell)
    plan = large_ch5_plan(spec.pairs, spec.density)
    case = large_case(spec.pairs, spec.density, profile, seed)
    return plan, case, baseline_on_plan(plan, case)


def build_sections(result: dict[str, Any], rendered: str | None,
                   tables: list[tuple[str, str]]) -> list[sections.Section]:
    out = [sections.summary(result), sections.table_5_4(result), sections.table_5_5(result),
           sections.table_5_6(result), sections.example(result),
           sections.cell_render(result, rendered)]
    fid = sections.fidelity(result)
    if fid is not None:
        out.insert(3, fid)
    per = sections.per_decision(result)
    if per is not None:
        out.insert(5 if fid is not None else 4, per)
    front = sections.frontier(result)
    if front is not None:
        out.insert(out.index(per) + 1 if per is not None else len(out) - 1, front)
    other = sections.benches(tables)
    if other is not None:
        out.append(other)
    out.append(sections.reproduce(result))
    return out


def write_report(result: dict[str, Any], frame: pd.DataFrame, out: str | Path,
                 render: bool = True, bench_sources: Sequence[str | Path] = ()) -> list[Path]:
    """Draw the figures and write ``report.md`` and ``report.html`` into ``out``."""
    out = Path(out)
    rendered = draw_figures(result, frame, out / "figures", render)
    return write_documents(result, out, rendered, bench_tables(bench_sources))


def write_documents(result: dict[str, Any], out: Path, rendered: str | None,
                    tables: list[tuple[str, str]]) -> list[Path]:
    """The two documents from a result whose figures are already drawn."""
    secs = build_sections(result, rendered, tables)
    md, page = out / "report.md", out / "report.html"
    md.write_text(to_markdown(TITLE, secs))
    page.write_text(to_html(TITLE, secs))
    return [md, page]
