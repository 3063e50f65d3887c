"""``assemblyzoo render``: pictures of the cells (docs/scenes.md#rendering, issue 3).

``assemblyzoo render wing|chair|stairs-N|grid-N [--op K] [--schedule FILE] [--time T]
--out FILE.png``; a wing schedule can also be replayed to a short video (``--video FILE.mp4``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from assemblyzoo.cli.common import (
    existing_file,
    int_in,
    non_negative_float,
    positive_int,
)
from assemblyzoo.errors import ScenarioError, UsageError


def cell_name(text: str) -> str:
    """An argparse type: ``wing``, ``chair``, ``stairs-N`` or ``grid-N`` (``grid-NxN``)."""
    from assemblyzoo.envs.chair.tasks import task_by_name

    if text == "wing":
        return text
    try:
        task_by_name(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"unknown task {text!r}: use wing, chair, stairs-N or "
                                         f"grid-N (grid-NxN)") from None
    return text


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("cell", metavar="CELL", type=cell_name,
                        help="wing, chair, stairs-N or grid-N (grid-NxN)")
    parser.add_argument("--op", type=int, default=None,
                        help="chair/blocks: operation index (-1: the last, complete one)")
    parser.add_argument("--seed", type=int, default=0,
                        help="chair/blocks: seed of the grasp-configuration sampler")
    parser.add_argument("--schedule", metavar="FILE", type=existing_file, default=None,
                        help="wing: an exported schedule (JSON) to pose the arms from")
    parser.add_argument("--time", type=non_negative_float, default=0.0,
                        help="wing: schedule time (s)")
    parser.add_argument("--coa", type=int_in(1, 5), default=1,
                        help="wing: condition of assembly 1..5")
    parser.add_argument("--rails", action="store_true", help="wing: robots on rails (Ch. 4)")
    parser.add_argument("--camera", default="overview", help="camera name (overview, top)")
    parser.add_argument("--width", type=positive_int, default=640, help="picture width (px)")
    parser.add_argument("--height", type=positive_int, default=480, help="picture height (px)")
    parser.add_argument("--out", metavar="FILE.png", default=None, help="picture to write")
    parser.add_argument("--video", metavar="FILE.mp4", default=None,
                        help="wing: replay --schedule to a video (needs imageio-ffmpeg)")
    parser.add_argument("--frames", type=positive_int, default=120, help="video frames")


def load_schedule(path: str) -> dict:
    """Read an exported wing schedule (docs/formats.md#schedule-file), checking the fields the
    replay uses."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ScenarioError(f"{path}: cannot read the schedule: {err}") from err
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a schedule is a JSON object")
    for field in ("cell", "robots"):
        if field not in data:
            raise ScenarioError(f"{path}: missing field {field!r}")
    if not isinstance(data["robots"], list):
        raise ScenarioError(f"{path}: robots must be a list")
    for i, r in enumerate(data["robots"]):
        if not isinstance(r, dict) or "name" not in r or not isinstance(r.get("timeline"),
                                                                         list):
            raise ScenarioError(f"{path}: robots[{i}] needs 'name' and a 'timeline' list")
        for j, iv in enumerate(r["timeline"]):
            for key in ("start", "end"):
                if not isinstance(iv, dict) or not isinstance(iv.get(key), int | float):
                    raise ScenarioError(f"{path}: robots[{i}].timeline[{j}].{key} must be a "
                                        f"number")
    return data


def _check(args: argparse.Namespace) -> None:
    """Options that do not fit the cell, before anything is built."""
    if args.out is None and args.video is None:
        raise UsageError("render: give --out FILE.png and/or --video FILE.mp4")
    if args.cell == "wing":
        if args.op is not None:
            raise UsageError("--op is for the chair and block cells, not the wing")
        if args.video is not None and args.schedule is None:
            raise UsageError("--video replays a schedule: give --schedule FILE")
        return
    for option, given in (("--schedule", args.schedule is not None),
                          ("--video", args.video is not None), ("--rails", args.rails)):
        if given:
            raise UsageError(f"{option} is for the wing cell, not {args.cell}")
    if args.op is not None:
        from assemblyzoo.envs.chair.tasks import task_by_name

        n = len(task_by_name(args.cell).operations)
        if not -n <= args.op < n:
            raise UsageError(f"--op {args.op}: {args.cell} has operations 0..{n - 1} "
                             f"(or -{n}..-1 from the end)")


def run(args: argparse.Namespace) -> int:
    _check(args)
    from assemblyzoo.envs.rendering import write_png

    if args.cell == "wing":
        from assemblyzoo.envs.wing import viewer as wing_viewer
        from assemblyzoo.envs.wing.scene import build_wing_scene

        schedule = load_schedule(args.schedule) if args.schedule else None
        if args.video is not None:
            assert schedule is not None  # checked above: --video needs --schedule
            n = wing_viewer.render_video(schedule, args.video, n_frames=args.frames,
                                    camera=args.camera, width=args.width, height=args.height)
            print(f"wrote {args.video} ({n} frames)", file=sys.stderr)
        if args.out is None:
            return 0
        scene = (wing_viewer.scene_for_schedule(schedule, args.coa) if schedule is not None
                 else build_wing_scene(args.coa, rails=args.rails))
        img = wing_viewer.render(scene, schedule, args.time, args.camera, args.width,
                                 args.height)
    else:
        import numpy as np

        from assemblyzoo.envs.chair import viewer as chair_viewer

        img = chair_viewer.render(args.cell, args.op, args.camera, args.width, args.height,
                            np.random.default_rng(args.seed))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    write_png(args.out, img)
    print(f"wrote {args.out} ({img.shape[1]}x{img.shape[0]})", file=sys.stderr)
    return 0
