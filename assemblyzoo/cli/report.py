"""``assemblyzoo report``: rebuild a main job's report, with other benchmarks' tables.

``assemblyzoo report --run runs/main --from runs/`` reads ``runs/main/results.json`` and
``dataset.parquet``, redraws the figures and writes ``report.md`` / ``report.html`` again,
adding the table of every benchmark result (``assemblyzoo bench NAME --json FILE``) found
under each ``--from`` path. Nothing is recomputed but the example case's two schedules.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from assemblyzoo.cli.common import existing_path
from assemblyzoo.errors import UsageError


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--run", default="runs/main", help="the main job's run folder")
    parser.add_argument("--from", dest="bench_sources", action="append", default=None,
                        type=existing_path, metavar="PATH",
                        help="benchmark JSON file or folder (repeatable; default: the run "
                             "folder's parent)")
    parser.add_argument("--no-render", action="store_true", help="skip the MuJoCo picture")
    parser.add_argument("--quiet", action="store_true", help="print nothing")


def load_result(folder: Path) -> dict:
    """The main job's ``results.json`` in ``folder``, checked before anything is redrawn."""
    path = folder / "results.json"
    hint = f"run 'assemblyzoo run --out {folder}' first"
    if not folder.is_dir():
        raise UsageError(f"--run {folder}: no such run folder", hint=hint)
    if not path.is_file():
        raise UsageError(f"{path} not found", hint=hint)
    if not (folder / "dataset.parquet").is_file():
        raise UsageError(f"{folder / 'dataset.parquet'} not found: the run is incomplete",
                         hint=f"finish it with 'assemblyzoo run --out {folder} --resume'")
    try:
        result = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"{path} is not valid JSON ({exc})", hint=hint) from None
    if not isinstance(result, dict) or result.get("job") != "main":
        raise UsageError(f'{path} is not a main-job result (no "job": "main")', hint=hint)
    return result


def run(args: argparse.Namespace) -> int:
    folder = Path(args.run)
    result = load_result(folder)
    import pandas as pd

    from assemblyzoo.training.main_job_summary import headline
    from assemblyzoo.training.report import bench_tables, draw_figures, write_documents

    frame = pd.read_parquet(folder / "dataset.parquet")
    result["headline"] = headline(result)  # a result of an older version reads the same
    rendered = draw_figures(result, frame, folder / "figures", render=not args.no_render)
    tables = bench_tables(args.bench_sources or [folder.parent])
    files = write_documents(result, folder, rendered, tables)
    if not args.quiet:
        print(f"report: {files[1]} ({len(tables)} other benchmark tables)")
    return 0
