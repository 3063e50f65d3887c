"""``assemblyzoo bench scale``: two-stage and SPIA times on generated wings up to 16 robots and
20 000 holes, with fitted growth exponents (issue 9; ``training/scale.py``).

``--sizes P:D,P:D,...`` overrides the sweep (P robot pairs, hole density D); ``--backend ray``
times the sizes as Ray tasks (one size per task; use no more workers than idle cores, or the
times include waiting for a core).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from assemblyzoo.progress import progress_bar


def parse_sizes(text: str | None) -> list[tuple[int, float]]:
    """``"2:1,8:2.4"`` -> [(2, 1.0), (8, 2.4)]; None -> the default sweep."""
    from assemblyzoo.training.scale import DEFAULT_SIZES

    if text is None:
        return list(DEFAULT_SIZES)
    out = []
    for part in text.split(","):
        p, sep, d = part.partition(":")
        try:
            out.append((int(p), float(d) if sep else 1.0))
        except ValueError:
            raise ValueError(f"--sizes: expected PAIRS:DENSITY, got {part!r}") from None
    return out


@dataclass(frozen=True, slots=True)
class ScaleBenchArgs:
    """The parameters of ``bench scale`` (its CLI options of the same names; ``sizes`` as
    :func:`parse_sizes` returns them)."""

    sizes: tuple[tuple[int, float], ...]
    repeats: int = 3
    profile: str = "ch5-1"
    seed: int = 0
    heuristic_id: int = 27


def run_benchmark(args: ScaleBenchArgs, progress: bool = False, backend: Any = None
                  ) -> dict[str, Any]:
    """The JSON-ready result: one row per size (in the order given) and the exponents."""
    sizes, repeats, profile = list(args.sizes), args.repeats, args.profile
    seed, heuristic_id = args.seed, args.heuristic_id
    from assemblyzoo.training.backends import LocalBackend
    from assemblyzoo.training.scale import SizeTask, fit_exponents, time_size

    if repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {repeats}")
    backend = backend or LocalBackend(1)
    tasks = [SizeTask(p, d, profile, seed, repeats, heuristic_id) for p, d in sizes]
    from assemblyzoo.envs.wing.large_cell import LargeCellSpec

    for t in tasks:  # check every size first: a bad one fails before anything is timed
        LargeCellSpec(t.pairs, t.density)
    rows: list[dict[str, Any] | None] = [None] * len(tasks)
    with progress_bar(total=len(tasks), enabled=progress, desc="bench scale", unit="sizes") as bar:
        for i, row in backend.imap_unordered(time_size, tasks):
            rows[i] = row
            bar.update()
    done = [r for r in rows if r is not None]
    return {"benchmark": "scale", "profile": profile, "seed": seed, "repeats": repeats,
            "heuristic_id": heuristic_id, "backend": backend.name, "workers": backend.workers,
            "sizes": done, "growth_exponent": fit_exponents(done),
            "max_robots": max(r["robots"] for r in done),
            "max_holes": max(r["holes"] for r in done)}


def format_table(result: dict[str, Any]) -> str:
    """The sweep as text: one line per size, then the exponents."""
    lines = [f"bench scale: {result['profile']}, {result['repeats']} failure instances per size "
             f"(median ms, one core), SPIA heuristic id {result['heuristic_id']}",
             f"{'cell':<16}{'robots':>7}{'holes':>8}{'leftover':>9}{'plan ms':>9}"
             f"{'2-stage ms':>11}{'SPIA ms':>9}{'2-st eff':>9}{'viol':>5}"]
    for r in result["sizes"]:
        lines.append(f"{r['cell']:<16}{r['robots']:>7}{r['holes']:>8}{r['leftover_tasks']:>9.0f}"
                     f"{r['plan_ms']:>9.1f}{r['two_stage_ms']:>11.1f}{r['spia_ms']:>9.1f}"
                     f"{r['two_stage_efficiency']:>9.1%}{r['separation_violations']:>5}")
    g = result["growth_exponent"]

    def f(v: float | None) -> str:
        return "n/a" if v is None else f"{v:.2f}"

    lines.append(f"growth exponent b (t ~ n^b): vs holes (4 robots) plan {f(g['plan_ms_vs_holes'])}"
                 f", two-stage {f(g['two_stage_ms_vs_holes'])}, SPIA {f(g['spia_ms_vs_holes'])};"
                 f" vs robots plan {f(g['plan_ms_vs_robots'])}, two-stage "
                 f"{f(g['two_stage_ms_vs_robots'])}, SPIA {f(g['spia_ms_vs_robots'])}; SPIA vs "
                 f"leftover tasks {f(g['spia_ms_vs_leftover_tasks'])}")
    return "\n".join(lines)
