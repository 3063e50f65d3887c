"""``assemblyzoo render``: pictures of the cells (docs/scenes.md#rendering, issue 3).

``assemblyzoo render wing|chair|stairs-N|grid-N [--op K] [--schedule FILE] [--time T]
--out FILE.png``; a wing schedule can also be replayed to a short video (``--video FILE.mp4``).
A schedule is drawn in its own cell (``viewer.scene_for_schedule``: a custom or generated wing in
its own fixture, the mock wing in the file's COA). An option that does not apply to the cell or
to the other options is an error, as is an ``--out`` not ending ``.png`` or a ``--video`` not
ending ``.mp4`` (docs/cli.md#error-contract).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from assemblyzoo.cli.common import (
    check_output_file,
    existing_file,
    int_in,
    non_negative_float,
    positive_int,
    refuse_option,
    seed_int,
)
from assemblyzoo.errors import ScenarioError, UsageError

DEFAULT_FRAMES = 120  # --frames of --video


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
    parser.add_argument("--seed", type=seed_int, default=None,
                        help="chair/blocks: seed of the grasp-configuration sampler (default 0)")
    parser.add_argument("--schedule", metavar="FILE", type=existing_file, default=None,
                        help="wing: an exported schedule (JSON) to pose the arms from, in the "
                             "schedule's own cell")
    parser.add_argument("--time", type=non_negative_float, default=None,
                        help="wing with --schedule: schedule time (s; default 0)")
    parser.add_argument("--coa", type=int_in(1, 5), default=None,
                        help="wing without --schedule: condition of assembly 1..5 (default 1)")
    parser.add_argument("--rails", action="store_true",
                        help="wing without --schedule: robots on rails (Ch. 4)")
    parser.add_argument("--camera", default="overview", choices=["overview", "top"],
                        help="camera name")
    parser.add_argument("--width", type=positive_int, default=640, help="picture width (px)")
    parser.add_argument("--height", type=positive_int, default=480, help="picture height (px)")
    parser.add_argument("--out", metavar="FILE.png", default=None, help="picture to write (PNG)")
    parser.add_argument("--video", metavar="FILE.mp4", default=None,
                        help="wing: replay --schedule to a video (MP4; needs imageio-ffmpeg)")
    parser.add_argument("--frames", type=positive_int, default=None,
                        help=f"with --video: video frames (default {DEFAULT_FRAMES})")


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


def _refuse_given(args: argparse.Namespace, options: tuple[tuple[str, bool], ...],
                  why: str) -> None:
    """``refuse_option`` for the first of ``options`` (name, given) that was given."""
    for option, given in options:
        if given:
            refuse_option(option, why)


def _check_wing(args: argparse.Namespace) -> None:
    """The wing's options: ``--op``/``--seed`` are the chair's; ``--coa``/``--rails`` build the
    mock wing and do not apply to a schedule (it names its own cell); ``--time`` and
    ``--video`` need ``--schedule``."""
    _refuse_given(args, (("--op", args.op is not None), ("--seed", args.seed is not None)),
                  "is for the chair and block cells, not the wing")
    if args.schedule is not None:
        _refuse_given(args, (("--coa", args.coa is not None), ("--rails", args.rails)),
                      "does not apply with --schedule: the schedule file names its own cell "
                      "(docs/formats.md#schedule-file)")
        return
    _refuse_given(args, (("--video", args.video is not None),
                         ("--time", args.time is not None)),
                  "replays a schedule: give --schedule FILE")


def _check(args: argparse.Namespace) -> None:
    """Options that do not fit the cell, and the output files, before anything is built."""
    if args.out is None and args.video is None:
        raise UsageError("render: give --out FILE.png and/or --video FILE.mp4")
    check_output_file(args.out, "--out", suffixes=(".png",))
    check_output_file(args.video, "--video", suffixes=(".mp4",))
    if args.frames is not None and args.video is None:
        refuse_option("--frames", "counts the frames of --video: give --video FILE.mp4")
    if args.cell == "wing":
        _check_wing(args)
        return
    _refuse_given(args, (("--schedule", args.schedule is not None),
                         ("--video", args.video is not None), ("--rails", args.rails),
                         ("--coa", args.coa is not None), ("--time", args.time is not None)),
                  f"is for the wing cell, not {args.cell}")
    if args.op is not None:
        from assemblyzoo.envs.chair.tasks import task_by_name

        n = len(task_by_name(args.cell).operations)
        if not -n <= args.op < n:
            raise UsageError(f"--op {args.op}: {args.cell} has operations 0..{n - 1} "
                             f"(or -{n}..-1 from the end)")


def _wing_scene(args: argparse.Namespace, schedule: dict | None) -> Any:
    """The scene to draw: the schedule's own cell, or the mock wing of ``--coa``."""
    from assemblyzoo.envs.wing import viewer as wing_viewer
    from assemblyzoo.envs.wing.scene import build_wing_scene

    if schedule is None:
        return build_wing_scene(args.coa or 1, rails=args.rails)
    try:
        return wing_viewer.scene_for_schedule(schedule)
    except ScenarioError as err:
        raise UsageError(f"--schedule {args.schedule}: {err}",
                         hint="give a file written by `assemblyzoo schedule wing`") from err


def _render_wing(args: argparse.Namespace) -> Any:
    """The wing's picture (and video, written here); None when only a video was asked."""
    from assemblyzoo.envs.wing import viewer as wing_viewer

    schedule = load_schedule(args.schedule) if args.schedule else None
    scene = _wing_scene(args, schedule)
    if args.video is not None:
        assert schedule is not None  # checked: --video needs --schedule
        n = wing_viewer.render_video(schedule, args.video, n_frames=args.frames or DEFAULT_FRAMES,
                                     camera=args.camera, width=args.width, height=args.height,
                                     scene=scene)
        print(f"wrote {args.video} ({n} frames)", file=sys.stderr)
    if args.out is None:
        return None
    return wing_viewer.render(scene, schedule, args.time or 0.0, args.camera, args.width,
                              args.height)


def run(args: argparse.Namespace) -> int:
    _check(args)
    from assemblyzoo.envs.rendering import write_png

    if args.cell == "wing":
        img = _render_wing(args)
        if img is None:
            return 0
    else:
        import numpy as np

        from assemblyzoo.envs.chair import viewer as chair_viewer

        img = chair_viewer.render(args.cell, args.op, args.camera, args.width, args.height,
                                  np.random.default_rng(args.seed or 0))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    write_png(args.out, img)
    print(f"wrote {args.out} ({img.shape[1]}x{img.shape[0]})", file=sys.stderr)
    return 0
