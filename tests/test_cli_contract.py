"""The CLI's error contract (issue 15 item 2, docs/cli.md#error-contract), command by command.

A bad input prints one ``error:`` line naming the problem (and at most one ``hint:`` line),
exits 2 and leaves the files it was given alone; a failed check exits 1; Ctrl-C exits 130 and
says whether ``--resume`` continues; no traceback without ``--debug``. Every bad input here
must fail before any real work, so the whole table runs in seconds.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from assemblyzoo.cli import build_parser, main
from assemblyzoo.errors import CheckFailed, ScenarioError, UsageError
from assemblyzoo.progress import PREFIX


@dataclass(frozen=True)
class Bad:
    """One bad input: ``argv`` ({tmp} is the test's folder), the exit code, a regex the one
    message line must match, the paths (under {tmp}) that must not appear or change, and a
    setup that writes input files / patches a function the command calls."""

    argv: str
    code: int
    names: str
    untouched: tuple[str, ...] = ()
    setup: Callable[[Path, pytest.MonkeyPatch], None] | None = None


# -- setups: input files and interruptions ------------------------------------------------

def _write(name: str, text: str | bytes) -> Callable[[Path, pytest.MonkeyPatch], None]:
    def setup(tmp: Path, _: pytest.MonkeyPatch) -> None:
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)
    return setup


def _both(*setups: Callable[[Path, pytest.MonkeyPatch], None]
          ) -> Callable[[Path, pytest.MonkeyPatch], None]:
    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        for s in setups:
            s(tmp, mp)
    return setup


def _raise(target: str, exc: BaseException) -> Callable[[Path, pytest.MonkeyPatch], None]:
    """Patch ``module.attr`` (``target``) to raise ``exc`` when the command calls it."""
    module, _, attr = target.rpartition(".")

    def setup(_: Path, mp: pytest.MonkeyPatch) -> None:
        def boom(*a: object, **k: object) -> None:
            raise exc
        mp.setattr(f"{module}.{attr}", boom)
    return setup


def _interrupt_in_compiled_code() -> SystemError:
    """What Ctrl-C inside a numba function raises: ``SystemError`` caused by the
    ``KeyboardInterrupt`` (``cli.interrupted``)."""
    err = SystemError("CPUDispatcher(<function best_bid>) returned a result with an exception "
                      "set")
    err.__cause__ = KeyboardInterrupt()
    return err


def _no_ray_cluster(_: Path, mp: pytest.MonkeyPatch) -> None:
    """``ray.init(address="auto")`` as on a machine without a running cluster (patched, so
    that a cluster some other test started cannot answer)."""
    ray = pytest.importorskip("ray")
    mp.delenv("RAY_ADDRESS", raising=False)

    def init(*a: object, **k: object) -> None:
        raise ConnectionError("Could not find any running Ray instance. Please specify the one "
                              "to connect to by setting `--address` flag or `RAY_ADDRESS` "
                              "environment variable.")
    mp.setattr(ray, "init", init)
    mp.setattr(ray, "is_initialized", lambda: False)


def _without(*modules: str) -> Callable[[Path, pytest.MonkeyPatch], None]:
    """As if the optional extra providing ``modules`` were not installed."""
    def setup(_: Path, mp: pytest.MonkeyPatch) -> None:
        import sys

        for m in modules:
            mp.setitem(sys.modules, m, None)
    return setup


def _selection_frame_without(column: str) -> Callable[[Path, pytest.MonkeyPatch], None]:
    def setup(tmp: Path, _: pytest.MonkeyPatch) -> None:
        from assemblyzoo.policies.synthetic import synthetic_frame

        synthetic_frame(20).drop(columns=[column]).to_parquet(tmp / "bad.parquet")
    return setup


MAIN_MANIFEST = json.dumps({"profile": "ch5-1", "cases": 400, "seed": 7, "cell": "mock",
                            "folds": 3})
A_SCHEDULE = json.dumps({"cell": {}, "robots": [{"name": "r", "timeline": []}]})


def _clash_schedule(tmp: Path, _: pytest.MonkeyPatch) -> None:
    """Two arms drilling the same hole at the same time (tests/test_verify.py's clash)."""
    from assemblyzoo.envs.wing.geometry import wing_cell

    cell = wing_cell(1)
    plans = {"r_b1": [(7.0, 5.2)], "r_t1": [(7.0, 5.2)], "r_b2": [(16, 1)], "r_t2": [(22, 7)]}
    robots = [{"name": n, "timeline": [{"kind": "task", "task": 0, "start": 0.0, "end": 30.0,
                                        "x": x, "y": y, "radius": 0.0} for x, y in pts]}
              for n, pts in plans.items()]
    doc = {"cell": {"robots": [{"name": r.name, "base": list(r.base), "reach": r.reach,
                                "side": r.side} for r in cell.robots],
                    "d_ee": 2.0, "alpha": 1.5, "holes": [], "name": "wing-coa1"},
           "meta": {"coa": 1}, "tasks": [], "robots": robots, "metrics": {}}
    (tmp / "clash.json").write_text(json.dumps(doc))


def _a_schedule(name: str, broken: str = "") -> Callable[[Path, pytest.MonkeyPatch], None]:
    """A small schedule file of the mock wing (version 2, COA 1): r_b1 drills hole 1, r_b2
    hole 2. ``broken``: ``undrilled`` leaves hole 2 undrilled, ``unknown`` adds an interval of
    a task 7 that is not in tasks, ``custom`` makes it a version-2 file of a custom cell (no
    COA, no elements: nothing to build a 3D scene from)."""
    def setup(tmp: Path, _: pytest.MonkeyPatch) -> None:
        from assemblyzoo.envs.wing.geometry import wing_cell

        holes = [{"id": i, "x": x, "y": y, "service_time": 30.0, "tool": "3/8"}
                 for i, x, y in ((1, 4.0, 2.0), (2, 20.0, 3.0))]

        def drill(task: int, x: float, y: float) -> list[dict]:
            return [{"kind": "task", "task": task, "start": 0.0, "end": 30.0, "x": x, "y": y,
                     "radius": 0.0}]
        timelines = {"r_b1": drill(1, 4.0, 2.0),
                     "r_t1": [], "r_b2": [] if broken == "undrilled" else drill(2, 20.0, 3.0),
                     "r_t2": drill(7, 20.0, 8.0) if broken == "unknown" else []}
        custom = broken == "custom"
        doc = {"format": "assemblyzoo.wing_schedule/2", "meta": {"coa": None if custom else 1},
               "cell": {"name": "my-wing" if custom else "wing-coa1", "d_ee": 2.0,
                        "alpha": 1.5, "holes": holes,
                        "robots": [{"name": r.name, "base": list(r.base), "reach": r.reach,
                                    "side": r.side} for r in wing_cell(1).robots]},
               "tasks": [dict(h, radius=0.0, holes=[h["id"]]) for h in holes],
               "robots": [{"name": n, "timeline": t} for n, t in timelines.items()],
               "metrics": {}}
        (tmp / name).write_text(json.dumps(doc))
    return setup


def _far_pair_cell(tmp: Path, _: pytest.MonkeyPatch) -> None:
    """A custom cell whose second robot pair stands 200 ft down the span, reaching no hole."""
    from assemblyzoo.envs.wing.custom_cell import cell_to_dict
    from assemblyzoo.envs.wing.geometry import wing_cell

    doc = cell_to_dict(wing_cell(1))
    doc["holes"] = [h for h in doc["holes"] if h["x"] <= 8.0]
    for r in doc["robots"]:
        if r["pair"] == 1:
            r["base"] = [200.0, r["base"][1]]
    (tmp / "far.json").write_text(json.dumps(doc))


def pending(owner: str) -> pytest.MarkDecorator:
    return pytest.mark.xfail(strict=False, reason=f"pending {owner}")


from tests.policy_files import per_decision_file  # noqa: E402  (issue 26 B's setups)

D = "dataset spia --cases 5 --out {tmp}/d.parquet"
PD = "train per-decision --cases 3 --iterations 1 --chunk 1 --out {tmp}/pd.json"
FR = "bench frontier --rungs S --cases 1 --json {tmp}/b.json"
EV = "evaluate --env wing_auction_v0 --episodes 1 --json {tmp}/e.json"

CASES = [
    # -- run -----------------------------------------------------------------------------
    pytest.param(Bad("run --cases 3 --out {tmp}/m", 2, r"--cases: must be >= 10", ("m",)),
                 id="run-cases-below-minimum"),
    pytest.param(Bad("run --workers 0 --out {tmp}/m", 2, r"--workers: must be >= 1", ("m",)),
                 id="run-workers-0"),
    pytest.param(Bad("run --folds 1 --out {tmp}/m", 2, r"--folds: must be >= 2", ("m",)),
                 id="run-folds-1"),
    pytest.param(Bad("run --cases x --out {tmp}/m", 2, r"--cases: expected an integer",
                     ("m",)), id="run-cases-not-a-number"),
    pytest.param(Bad("run --address auto --out {tmp}/m", 2, r"--address is for the ray",
                     ("m",)), id="run-address-without-ray"),
    pytest.param(Bad("run --cell pairs=x --out {tmp}/m", 2, r"--cell 'pairs=x'", ("m",)),
                 id="run-bad-cell"),
    pytest.param(Bad("run --from {tmp}/nowhere --out {tmp}/m", 2, r"nowhere: no such file",
                     ("m",)), id="run-from-missing"),
    pytest.param(Bad("run --out {tmp}/afile", 2, r"afile is a file", ("afile",),
                     _write("afile", "keep")), id="run-out-is-a-file"),
    pytest.param(Bad("run --cases 10 --out {tmp}/m --resume --json {tmp}/r.json", 2,
                     r"holds a run of .*drop --resume", ("m/manifest.json", "r.json"),
                     _write("m/manifest.json", MAIN_MANIFEST)), id="run-mismatched-resume"),
    pytest.param(Bad("run --cases 10 --out {tmp}/m --json {tmp}/r.json", 130,
                     r"^interrupted; rerun the same command with --resume", ("r.json",),
                     _raise("assemblyzoo.training.main_job.run_main_job", KeyboardInterrupt())),
                 id="run-interrupted"),
    # -- bench ---------------------------------------------------------------------------
    pytest.param(Bad("bench nope", 2, r"invalid choice: 'nope'"), id="bench-unknown"),
    pytest.param(Bad("bench spia --cases 0 --json {tmp}/b.json", 2, r"--cases: must be >= 1",
                     ("b.json",)), id="bench-spia-cases-0"),
    pytest.param(Bad("bench spia --workers 0 --json {tmp}/b.json", 2, r"--workers: must be",
                     ("b.json",)), id="bench-spia-workers-0"),
    pytest.param(Bad("bench spia --timing-cases -1 --json {tmp}/b.json", 2, r"--timing-cases",
                     ("b.json",)), id="bench-spia-timing-negative"),
    pytest.param(Bad("bench spia --cases 2 --address auto --json {tmp}/b.json", 2,
                     r"--address is for the ray backend", ("b.json",)),
                 id="bench-spia-address-without-ray"),
    pytest.param(Bad("bench spia --cases 2 --backend ray --address auto --json {tmp}/b.json", 2,
                     r"--address auto: no Ray cluster there", ("b.json",), _no_ray_cluster),
                 id="bench-spia-no-ray-cluster"),
    pytest.param(Bad("bench spia --cases 2 --workers 1 --json {tmp}/b.json", 130, r"^interrupted$",
                     ("b.json",), _raise("assemblyzoo.training.experiments.spia_bench."
                                         "run_benchmark", KeyboardInterrupt())),
                 id="bench-spia-interrupted"),
    pytest.param(Bad("bench spia --cases 2 --workers 1 --json {tmp}/b.json", 1,
                     r"inconsistent: 3 cases",
                     ("b.json",), _raise("assemblyzoo.training.experiments.spia_bench."
                                         "run_benchmark", CheckFailed("inconsistent: 3 cases"))),
                 id="bench-check-failed"),
    pytest.param(Bad("bench two-stage --coas 0,7 --json {tmp}/b.json", 2, r"--coas: must be "
                     r"in 1\.\.5", ("b.json",)), id="bench-two-stage-coas"),
    pytest.param(Bad("bench two-stage --profile ch9 --json {tmp}/b.json", 2,
                     r"unknown failure profile 'ch9'", ("b.json",)),
                 id="bench-two-stage-profile"),
    pytest.param(Bad("bench two-stage --overlap-fraction 2 --json {tmp}/b.json", 2,
                     r"--overlap-fraction: must be in \[0, 1\]", ("b.json",)),
                 id="bench-two-stage-fraction"),
    pytest.param(Bad("bench per-decision --optimum-limit 0 --json {tmp}/b.json", 2,
                     r"--optimum-limit: must be > 0", ("b.json",)),
                 id="bench-per-decision-limit"),
    pytest.param(Bad("bench per-decision --rl-steps -1 --json {tmp}/b.json", 2,
                     r"--rl-steps: must be >= 0", ("b.json",)),
                 id="bench-per-decision-rl-steps"),
    pytest.param(Bad("bench per-decision --cases 5 --first-train-case 3 --json {tmp}/b.json",
                     2, r"--first-train-case is 3, inside the held-out cases 0\.\.4",
                     ("b.json",)), id="bench-per-decision-first-train-case"),
    pytest.param(Bad("bench per-decision --policy-out {tmp}/p.txt --json {tmp}/b.json", 2,
                     r"--policy-out .*expected a \.json file name", ("b.json",)),
                 id="bench-per-decision-policy-out"),
    pytest.param(Bad(FR + " --resume", 2, r"--resume needs --parts DIR", ("b.json",)),
                 id="bench-frontier-resume-without-parts"),
    pytest.param(Bad(FR + " --parts {tmp}/p --resume", 2, r"^error: resume: ",
                     ("b.json", "p/manifest.json"),
                     _write("p/manifest.json", json.dumps({"seed": 99}))),
                 id="bench-frontier-mismatched-resume"),
    pytest.param(Bad(FR + " --parts {tmp}/p", 130,
                     r"^interrupted; finished parts are in .*p/: .*--resume to continue",
                     ("b.json",), _raise("assemblyzoo.training.experiments.frontier_bench."
                                         "run_benchmark", KeyboardInterrupt())),
                 id="bench-frontier-interrupted"),
    pytest.param(Bad(FR, 130, r"^interrupted$", ("b.json",),
                     _raise("assemblyzoo.training.experiments.frontier_bench.run_benchmark",
                            _interrupt_in_compiled_code())),
                 id="bench-frontier-interrupted-without-parts"),
    pytest.param(Bad("bench selection --data {tmp}/none.parquet --json {tmp}/b.json", 2,
                     r"none\.parquet: no such file", ("b.json",)),
                 id="bench-selection-missing-data"),
    pytest.param(Bad("bench selection --data {tmp}/junk.parquet --json {tmp}/b.json", 2,
                     r"[Pp]arquet", ("b.json", "junk.parquet"),
                     _write("junk.parquet", b"not parquet")), id="bench-selection-junk-data"),
    pytest.param(Bad("bench selection --folds 1 --json {tmp}/b.json", 2, r"--folds",
                     ("b.json",)), id="bench-selection-folds"),
    pytest.param(Bad("bench mobility --bottom 1.5 --json {tmp}/b.json", 2, r"--bottom",
                     ("b.json",)), id="bench-mobility-bottom"),
    pytest.param(Bad("bench mobility --profiles ch4-1,nope --json {tmp}/b.json", 2,
                     r"unknown failure profile 'nope'", ("b.json",)),
                 id="bench-mobility-profiles"),
    pytest.param(Bad("bench chair --runs 0 --json {tmp}/b.json", 2, r"--runs: must be >= 1",
                     ("b.json",)), id="bench-chair-runs"),
    pytest.param(Bad("bench chair --time-limit nan --json {tmp}/b.json", 2,
                     r"--time-limit: must be a finite number", ("b.json",)),
                 id="bench-chair-nan"),
    pytest.param(Bad("bench scaling --problems stairs-x --json {tmp}/b.json", 2,
                     r"unknown task 'stairs-x'", ("b.json",)), id="bench-scaling-problem"),
    pytest.param(Bad("bench scale --sizes 0:1 --json {tmp}/b.json", 2, r"pairs must be in",
                     ("b.json",)), id="bench-scale-sizes"),
    pytest.param(Bad("bench scale --heuristic 40 --json {tmp}/b.json", 2,
                     r"--heuristic: must be in 0\.\.31", ("b.json",)),
                 id="bench-scale-heuristic"),
    pytest.param(Bad("bench scenes --coa 9 --json {tmp}/b.json", 2, r"--coa: must be in 1\.\.5",
                     ("b.json",)), id="bench-scenes-coa"),
    pytest.param(Bad("bench envs --episodes 0 --json {tmp}/b.json", 2, r"episodes",
                     ("b.json",)), id="bench-envs-episodes"),
    # -- plan ----------------------------------------------------------------------------
    pytest.param(Bad("plan nope --out {tmp}/p.json", 2, r"unknown task 'nope'", ("p.json",)),
                 id="plan-unknown-task"),
    pytest.param(Bad("plan chair --budget 0 --out {tmp}/p.json", 2, r"--budget: must be >= 1",
                     ("p.json",)), id="plan-budget-0"),
    pytest.param(Bad("plan stairs-1 --time-limit -1 --out {tmp}/p.json", 2,
                     r"--time-limit: must be > 0", ("p.json",)), id="plan-time-limit"),
    # -- render --------------------------------------------------------------------------
    pytest.param(Bad("render wing --time -5 --out {tmp}/c.png", 2, r"--time: must be >= 0",
                     ("c.png",)), id="render-negative-time"),
    pytest.param(Bad("render table --out {tmp}/c.png", 2, r"unknown task 'table'", ("c.png",)),
                 id="render-unknown-cell"),
    pytest.param(Bad("render chair", 2, r"give --out"), id="render-no-output"),
    pytest.param(Bad("render wing --schedule {tmp}/none.json --out {tmp}/c.png", 2,
                     r"none\.json: no such file", ("c.png",)), id="render-missing-schedule"),
    pytest.param(Bad("render wing --schedule {tmp}/s.json --out {tmp}/c.png", 2,
                     r"s\.json: cannot read the schedule", ("c.png", "s.json"),
                     _write("s.json", "{not json")), id="render-schedule-not-json"),
    pytest.param(Bad("render chair --op 99 --out {tmp}/c.png", 2, r"--op 99: chair has "
                     r"operations", ("c.png",)), id="render-op-out-of-range"),
    pytest.param(Bad("render chair --schedule {tmp}/s.json --out {tmp}/c.png", 2,
                     r"--schedule is for the wing", ("c.png",), _write("s.json", A_SCHEDULE)),
                 id="render-schedule-on-chair"),
    pytest.param(Bad("render wing --width 0 --out {tmp}/c.png", 2, r"--width: must be >= 1",
                     ("c.png",)), id="render-width-0"),
    # -- train ---------------------------------------------------------------------------
    pytest.param(Bad("train nope", 2, r"invalid choice: 'nope'"), id="train-unknown"),
    pytest.param(Bad("train selector --data {tmp}/none.parquet --out {tmp}/p.json", 2,
                     r"--data: .*none\.parquet: no such file", ("p.json",)),
                 id="train-selector-missing-data"),
    pytest.param(Bad("train selector --data {tmp}/bad.parquet --method axis --out {tmp}/p.json",
                     2, r"eff_31", ("p.json", "bad.parquet"), _selection_frame_without("eff_31")),
                 id="train-selector-missing-column"),
    pytest.param(Bad("train selector --data {tmp}/d.parquet --n-clusters 0 --out {tmp}/p.json",
                     2, r"--n-clusters: must be >= 1", ("p.json",), _write("d.parquet", b"")),
                 id="train-selector-clusters-0"),
    pytest.param(Bad(PD + " --workers 0", 2, r"--workers: must be >= 1", ("pd.json",)),
                 id="train-per-decision-workers-0"),
    pytest.param(Bad(PD + " --rl-out {tmp}/m.pt", 2, r"--rl-out: expected a PATH\.zip",
                     ("pd.json", "m.pt")), id="train-per-decision-rl-out"),
    pytest.param(Bad(PD + " --address auto", 2, r"--address is for the ray backend",
                     ("pd.json", "pd.json.parts")), id="train-per-decision-address"),
    pytest.param(Bad(PD + " --backend ray --address auto", 2, r"no Ray cluster there",
                     ("pd.json", "pd.json.parts"), _no_ray_cluster),
                 id="train-per-decision-no-ray-cluster"),
    pytest.param(Bad(PD + " --resume", 2, r"^error: resume: ", ("pd.json",
                                                                "pd.json.parts/manifest.json"),
                     _write("pd.json.parts/manifest.json", json.dumps({"seed": 99}))),
                 id="train-per-decision-mismatched-resume"),
    pytest.param(Bad(PD, 130, r"^interrupted; .*--resume to continue", ("pd.json",),
                     _raise("assemblyzoo.training.per_decision_train.train_per_decision",
                            KeyboardInterrupt())), id="train-per-decision-interrupted"),
    pytest.param(Bad("train rl --env nonsense_v0 --out {tmp}/rl", 2,
                     r"--env: unknown env 'nonsense_v0'", ("rl",)), id="train-rl-unknown-env"),
    pytest.param(Bad("train rl --steps 0 --out {tmp}/rl", 2, r"--steps: must be >= 1", ("rl",)),
                 id="train-rl-steps-0"),
    pytest.param(Bad("train rl --out {tmp}/rl --json {tmp}/r.json", 2,
                     r"torch|stable_baselines3", ("rl", "r.json"),
                     _without("torch", "stable_baselines3")), id="train-rl-without-the-extra"),
    # -- evaluate ------------------------------------------------------------------------
    pytest.param(Bad("evaluate --env nonsense_v0 --json {tmp}/e.json", 2,
                     r"unknown env 'nonsense_v0'", ("e.json",)), id="evaluate-unknown-env"),
    pytest.param(Bad(EV.replace("--episodes 1", "--episodes 0"), 2, r"--episodes: must be >= 1",
                     ("e.json",)), id="evaluate-episodes-0"),
    pytest.param(Bad(EV + " --policy {tmp}/none.json", 2, r"none\.json: no such file",
                     ("e.json",)), id="evaluate-missing-policy"),
    pytest.param(Bad(EV + " --policy fixed:40", 2, r"--policy fixed:40: .*0\.\.31",
                     ("e.json",)), id="evaluate-fixed-out-of-range"),
    pytest.param(Bad(EV + " --policy greedy", 2, r"unknown policy 'greedy'", ("e.json",)),
                 id="evaluate-unknown-policy"),
    pytest.param(Bad(EV + " --policy {tmp}/pol.json", 2, r"pol\.json", ("e.json", "pol.json"),
                     _write("pol.json", "{not json")), id="evaluate-policy-not-json",),
    # -- schedule (verify/schedule owner) --------------------------------------------------
    pytest.param(Bad("schedule wing --cell-file {tmp}/none.json --out {tmp}/s.json", 2,
                     r"none\.json", ("s.json",)), id="schedule-missing-cell-file"),
    pytest.param(Bad("schedule wing --cell-file {tmp}/c.json --out {tmp}/s.json", 2,
                     r"c\.json", ("s.json", "c.json"), _write("c.json", "{not json")),
                 id="schedule-cell-file-not-json"),
    pytest.param(Bad("schedule wing --method spia --heuristic 40 --out {tmp}/s.json", 2,
                     r"--heuristic", ("s.json",)), id="schedule-heuristic-40"),
    pytest.param(Bad("schedule wing --coa 9 --out {tmp}/s.json", 2, r"--coa|COA|coa",
                     ("s.json",)), id="schedule-coa-9",),
    pytest.param(Bad("schedule wing --profile nope --out {tmp}/s.json", 2,
                     r"unknown failure profile 'nope'", ("s.json",)),
                 id="schedule-unknown-profile"),
    # -- dataset (dataset owner) -----------------------------------------------------------
    pytest.param(Bad(D + " --workers -1", 2, r"--workers", ("d.parquet", "d.parquet.parts")),
                 id="dataset-workers-negative"),
    pytest.param(Bad(D.replace("--cases 5", "--cases 0"), 2, r"--cases",
                     ("d.parquet", "d.parquet.parts")), id="dataset-cases-0",),
    pytest.param(Bad("dataset nope --out {tmp}/d.parquet", 2, r"invalid choice: 'nope'",
                     ("d.parquet",)), id="dataset-unknown-kind"),
    pytest.param(Bad("dataset spia --cases 5", 2, r"required: --out"), id="dataset-no-out"),
    pytest.param(Bad(D + " --resume", 2, r"resume", ("d.parquet",
                                                     "d.parquet.parts/manifest.json"),
                     _write("d.parquet.parts/manifest.json", json.dumps({"seed": 99}))),
                 id="dataset-mismatched-resume"),
    pytest.param(Bad(D, 130, r"^interrupted.*--resume", ("d.parquet",),
                     _raise("assemblyzoo.training.backends.dataset.generate_dataset",
                            KeyboardInterrupt())), id="dataset-interrupted",),
    # -- verify (verify/schedule owner) ----------------------------------------------------
    pytest.param(Bad("verify wing {tmp}/none.json --json {tmp}/v.json", 2, r"none\.json",
                     ("v.json",)), id="verify-missing-file",),
    pytest.param(Bad("verify wing {tmp}/s.json --json {tmp}/v.json", 2, r"s\.json",
                     ("v.json", "s.json"), _write("s.json", "[]")), id="verify-not-a-schedule",),
    pytest.param(Bad("verify wing {tmp}/clash.json --quiet", 1, r"clash|contact|separation",
                     ("clash.json",), _clash_schedule), id="verify-clash-fails-the-check",),
    # -- report --------------------------------------------------------------------------
    pytest.param(Bad("report --run {tmp}/none", 2, r"--run .*none: no such run folder"),
                 id="report-missing-run"),
    pytest.param(Bad("report --run {tmp}/m", 2, r"results\.json is not valid JSON",
                     ("m/results.json",), _both(_write("m/results.json", "{oops"),
                                                _write("m/dataset.parquet", b"x"))),
                 id="report-results-not-json"),
    pytest.param(Bad("report --run {tmp}/m", 2, r"not a main-job result", ("m/results.json",),
                     _both(_write("m/results.json", '{"job": "other"}'),
                           _write("m/dataset.parquet", b"x"))), id="report-not-a-main-job"),
    pytest.param(Bad("report --run {tmp}/m", 2, r"dataset\.parquet not found",
                     ("m/results.json",), _write("m/results.json", '{"job": "main"}')),
                 id="report-incomplete-run"),
    pytest.param(Bad("report --run {tmp}/m --from {tmp}/none", 2, r"none: no such file"),
                 id="report-from-missing"),
    # -- issue 26 (A): schedule, verify, render -----------------------------------------
    pytest.param(Bad("schedule wing --heuristic 3 --out {tmp}/s.json", 2,
                     r"--heuristic applies to --method spia, not two-stage", ("s.json",)),
                 id="schedule-heuristic-without-spia"),
    pytest.param(Bad("schedule wing --method greedy --time-limit 5 --out {tmp}/s.json", 2,
                     r"--time-limit applies to --method optimum, not greedy", ("s.json",)),
                 id="schedule-time-limit-without-optimum"),
    pytest.param(Bad("schedule wing --cell-file {tmp}/far.json --coa 2 --out {tmp}/s.json", 2,
                     r"--coa does not apply with --cell-file", ("s.json", "far.json"),
                     _far_pair_cell), id="schedule-coa-with-cell-file"),
    pytest.param(Bad("schedule wing --cell-file {tmp}/far.json --out {tmp}/s.json", 2,
                     r"robot pair 1 \(r_b2, r_t2\): .*reach no hole", ("s.json", "far.json"),
                     _far_pair_cell), id="schedule-pair-reaches-no-hole"),
    pytest.param(Bad("schedule wing --seed -1 --out {tmp}/s.json", 2,
                     r"--seed: a seed is an integer >= 0", ("s.json",)),
                 id="schedule-negative-seed"),
    pytest.param(Bad("schedule wing --out {tmp}/s", 2, r"--out .*s is a folder", ("s",),
                     _write("s/keep.txt", "x")), id="schedule-out-is-a-folder"),
    pytest.param(Bad("schedule wing --out {tmp}/f.txt/s.json", 2,
                     r"--out .*f\.txt is a file, not a folder", ("f.txt",), _write("f.txt", "x")),
                 id="schedule-out-under-a-file"),
    pytest.param(Bad("verify wing {tmp}/s.json --max-frames -5", 2,
                     r"--max-frames: must be >= 1", ("s.json",), _a_schedule("s.json")),
                 id="verify-max-frames-negative"),
    pytest.param(Bad("verify wing {tmp}/s.json --standoff -1", 2,
                     r"--standoff: must be in \[0, 0\.05\] m", ("s.json",), _a_schedule("s.json")),
                 id="verify-standoff-negative"),
    pytest.param(Bad("verify wing {tmp}/s.json --quiet", 1, r"s\.json: hole 2 is never drilled",
                     ("s.json",), _a_schedule("s.json", "undrilled")),
                 id="verify-hole-never-drilled"),
    pytest.param(Bad("verify wing {tmp}/s.json --quiet", 1,
                     r"s\.json: r_t2 at 0 s: task 7 is not in tasks", ("s.json",),
                     _a_schedule("s.json", "unknown")), id="verify-unknown-task"),
    pytest.param(Bad("verify wing {tmp}/s.json --quiet --json {tmp}/v.json", 2,
                     r"s\.json: cell\.holes\[0\]\.element: missing", ("s.json", "v.json"),
                     _a_schedule("s.json", "custom")), id="verify-custom-cell-without-elements"),
    pytest.param(Bad("render wing --out {tmp}/x.jpg", 2, r"--out .*x\.jpg: expected a \.png",
                     ("x.jpg",)), id="render-out-not-png"),
    pytest.param(Bad("render wing --schedule {tmp}/s.json --video {tmp}/v.avi", 2,
                     r"--video .*v\.avi: expected a \.mp4", ("v.avi", "s.json"),
                     _a_schedule("s.json")), id="render-video-not-mp4"),
    pytest.param(Bad("render wing --seed 3 --out {tmp}/x.png", 2, r"--seed is for the chair",
                     ("x.png",)), id="render-seed-on-wing"),
    pytest.param(Bad("render wing --schedule {tmp}/s.json --coa 3 --out {tmp}/x.png", 2,
                     r"--coa does not apply with --schedule", ("x.png", "s.json"),
                     _a_schedule("s.json")), id="render-coa-with-schedule"),
    pytest.param(Bad("render wing --schedule {tmp}/s.json --rails --out {tmp}/x.png", 2,
                     r"--rails does not apply with --schedule", ("x.png", "s.json"),
                     _a_schedule("s.json")), id="render-rails-with-schedule"),
    pytest.param(Bad("render chair --coa 2 --out {tmp}/x.png", 2,
                     r"--coa is for the wing cell, not chair", ("x.png",)),
                 id="render-coa-on-chair"),
    pytest.param(Bad("render wing --time 5 --out {tmp}/x.png", 2, r"--time replays a schedule",
                     ("x.png",)), id="render-time-without-schedule"),
    pytest.param(Bad("render wing --frames 10 --out {tmp}/x.png", 2,
                     r"--frames counts the frames of --video", ("x.png",)),
                 id="render-frames-without-video"),
    pytest.param(Bad("render wing --camera side --out {tmp}/x.png", 2,
                     r"--camera: invalid choice: 'side'", ("x.png",)), id="render-unknown-camera"),
    pytest.param(Bad("render wing --schedule {tmp}/s.json --out {tmp}/x.png", 2,
                     r"--schedule .*s\.json: cell\.holes\[0\]\.element", ("x.png", "s.json"),
                     _a_schedule("s.json", "custom")), id="render-custom-cell-without-elements"),
    # -- issue 26 (B): policy files, evaluate, train --------------------------------------
    pytest.param(Bad(EV + " --policy {tmp}/m.zip", 2, r"m\.zip: not a readable SB3 model zip",
                     ("e.json", "m.zip"), _write("m.zip", b"PK\x03\x04\x14\x00\x00truncated")),
                 id="evaluate-truncated-sb3-zip"),
    pytest.param(Bad(EV + " --policy {tmp}/pd.json", 2,
                     r"policy file .*pd\.json: trees\[0\]\.left\[\d+\]: a child",
                     ("e.json", "pd.json"), per_decision_file("pd.json", bad_child=True)),
                 id="evaluate-per-decision-tree-index-out-of-range"),
    pytest.param(Bad(EV + " --policy {tmp}/pd.json", 2,
                     r"pd\.json does not match wing_auction_v0: it was trained on ch5-2 cases",
                     ("e.json", "pd.json"), per_decision_file("pd.json", "ch5-2")),
                 id="evaluate-policy-of-another-profile"),
    pytest.param(Bad(EV + " --seed -1", 2, r"--seed: a seed is an integer >= 0, got -1",
                     ("e.json",)), id="evaluate-negative-seed"),
    pytest.param(Bad("evaluate --env chair_assembly_v0 --policy random --case-seeds 3,4 "
                     "--json {tmp}/e.json", 2, r"--case-seeds applies to the wing envs",
                     ("e.json",)), id="evaluate-case-seeds-off-the-wing"),
    pytest.param(Bad("evaluate --env assemblyzoo/ChairAnytime-v0 --policy random --profile "
                     "ch5-2 --json {tmp}/e.json", 2, r"--profile applies to the wing envs",
                     ("e.json",)), id="evaluate-profile-off-the-wing"),
    pytest.param(Bad(EV + " --cases 0:3", 2, r"--cases needs --dataset-seed", ("e.json",)),
                 id="evaluate-cases-without-dataset-seed"),
    pytest.param(Bad(EV + " --dataset-seed 0 --cases 3:1", 2, r"--cases: LO must be below HI",
                     ("e.json",)), id="evaluate-cases-empty"),
    pytest.param(Bad(EV + " --case-seeds 3,4", 2, r"--episodes does not apply with named cases",
                     ("e.json",)), id="evaluate-episodes-with-named-cases"),
    pytest.param(Bad(EV + " --allow-mismatch", 2, r"--allow-mismatch applies to a policy file",
                     ("e.json",)), id="evaluate-allow-mismatch-without-a-file"),
    pytest.param(Bad(PD.replace("{tmp}/pd.json", "{tmp}/d.json"), 2, r"--out .*d\.json is a "
                     r"folder", ("d.json", "d.json.tmp", "d.json.parts"),
                     _write("d.json/keep.txt", "x")), id="train-per-decision-out-is-a-folder"),
    pytest.param(Bad(PD.replace("{tmp}/pd.json", "{tmp}/x.json.parts/manifest.json"), 2,
                     r"--out .*inside .*x\.json\.parts/", ("x.json.parts",),
                     _write("x.json.parts/manifest.json", '{"seed": 0}')),
                 id="train-per-decision-out-inside-parts"),
    pytest.param(Bad(PD.replace("pd.json", "pd.txt"), 2, r"--out .*pd\.txt: expected a \.json",
                     ("pd.txt", "pd.txt.parts")), id="train-per-decision-out-not-json"),
    pytest.param(Bad(PD + " --seed -1", 2, r"--seed: a seed is an integer >= 0",
                     ("pd.json", "pd.json.parts")), id="train-per-decision-negative-seed"),
    pytest.param(Bad(PD + " --rl-steps 100", 2, r"--rl-steps applies with --rl-out",
                     ("pd.json", "pd.json.parts")), id="train-per-decision-rl-steps-without-rl"),
    pytest.param(Bad(PD + " --rl-out {tmp}/x.zip.parts/m.zip", 2, r"--rl-out .*inside",
                     ("pd.json", "pd.json.parts", "x.zip.parts")),
                 id="train-per-decision-rl-out-inside-parts"),
    pytest.param(Bad("train selector --data {tmp}/d.parquet --method forest --lambda 2 --out "
                     "{tmp}/p.json", 2, r"--lambda applies to the kmeans and axis methods",
                     ("p.json", "d.parquet"), _write("d.parquet", b"")),
                 id="train-selector-lambda-with-forest"),
    pytest.param(Bad("train selector --data {tmp}/d.parquet --method axis --n-clusters 3 --out "
                     "{tmp}/p.json", 2, r"--n-clusters applies to the kmeans methods",
                     ("p.json", "d.parquet"), _write("d.parquet", b"")),
                 id="train-selector-clusters-with-axis"),
    pytest.param(Bad("train selector --data {tmp}/d.parquet --seed -1 --out {tmp}/p.json", 2,
                     r"--seed: a seed is an integer >= 0", ("p.json",), _write("d.parquet", b"")),
                 id="train-selector-negative-seed"),
    pytest.param(Bad("train selector --data {tmp}/d.parquet --out {tmp}/p", 2,
                     r"--out .*p: expected a \.json", ("p", "d.parquet"),
                     _write("d.parquet", b"")), id="train-selector-out-not-json"),
    pytest.param(Bad("train rl --seed -1 --out {tmp}/rl", 2, r"--seed: a seed is an integer",
                     ("rl",)), id="train-rl-negative-seed"),
    pytest.param(Bad("train rl --out {tmp}/x.parts/rl", 2, r"--out .*inside .*x\.parts/",
                     ("x.parts",)), id="train-rl-out-inside-parts"),
    pytest.param(Bad("bench per-decision --cases 2 --seed -1 --json {tmp}/b.json", 2,
                     r"--seed: a seed is an integer >= 0", ("b.json",)),
                 id="bench-per-decision-negative-seed"),
    pytest.param(Bad("bench per-decision --cases 2 --optimum-limit 5 --json {tmp}/b.json", 2,
                     r"--optimum-limit applies with --optimum-cases", ("b.json",)),
                 id="bench-per-decision-optimum-limit-alone"),
    pytest.param(Bad("bench per-decision --cases 2 --optimum-cases 5 --json {tmp}/b.json", 2,
                     r"--optimum-cases is 5, more than the 2 held-out cases", ("b.json",)),
                 id="bench-per-decision-more-optimum-cases-than-cases"),
    pytest.param(Bad("schedule wing --method spia --base 3 --out {tmp}/s.json", 2,
                     r"--base applies to --method rollout, not spia", ("s.json",)),
                 id="schedule-base-without-rollout"),
    # -- issue 26 (C): seeds, --json, Ctrl-C, bench ---------------------------------------
    pytest.param(Bad("bench spia --cases 2", 130, r"^interrupted$", (),
                     _raise("assemblyzoo.cli.build_parser", KeyboardInterrupt())),
                 id="interrupted-while-parsing"),
    pytest.param(Bad("plan stairs-2 --out {tmp}/p.txt", 2, r"--out .*p\.txt: expected a \.json",
                     ("p.txt",)), id="plan-out-not-json"),
    pytest.param(Bad("plan stairs-2 --out {tmp}/p", 2, r"--out .*p is a folder", ("p",),
                     _write("p/keep.txt", "x")), id="plan-out-is-a-folder"),
    pytest.param(Bad("bench spia --cases 2 --seed -1 --json {tmp}/b.json", 2,
                     r"--seed: a seed is an integer >= 0, got -1", ("b.json",)),
                 id="bench-spia-negative-seed"),
    pytest.param(Bad(D + " --seed -3", 2, r"--seed: a seed is an integer >= 0",
                     ("d.parquet", "d.parquet.parts")), id="dataset-negative-seed"),
    pytest.param(Bad("run --seed -1 --out {tmp}/m", 2, r"--seed: a seed is an integer >= 0",
                     ("m",)), id="run-negative-seed"),
    pytest.param(Bad("plan chair --seed -2 --out {tmp}/p.json", 2,
                     r"--seed: a seed is an integer >= 0", ("p.json",)),
                 id="plan-negative-seed"),
    pytest.param(Bad("bench scaling --family --problems stairs-2 --json {tmp}/b.json", 2,
                     r"--problems does not apply with --family", ("b.json",)),
                 id="bench-scaling-problems-with-family"),
    pytest.param(Bad("bench spia --cases 2 --json {tmp}/d.parquet.parts/manifest.json", 2,
                     r"--json .*inside .*d\.parquet\.parts/, the finished parts of another run",
                     ("d.parquet.parts/manifest.json",),
                     _write("d.parquet.parts/manifest.json", '{"seed": 0}')),
                 id="json-inside-another-runs-parts"),
    pytest.param(Bad("bench spia --cases 2 --json {tmp}/out", 2, r"--json .*out is a folder",
                     ("out",), _write("out/keep.txt", "x")), id="json-is-a-folder"),
    pytest.param(Bad("bench spia --cases 2 --json {tmp}/f.txt/b.json", 2,
                     r"--json .*f\.txt is a file, not a folder", ("f.txt",),
                     _write("f.txt", "x")), id="json-under-a-file"),
    pytest.param(Bad(D.replace("d.parquet", "d.csv"), 2, r"--out .*d\.csv: expected a \.parquet",
                     ("d.csv", "d.csv.parts")), id="dataset-out-not-parquet"),
    pytest.param(Bad(D.replace("{tmp}/d.parquet", "{tmp}/x.parquet.parts/d.parquet"), 2,
                     r"inside .*x\.parquet\.parts/", ("x.parquet.parts",),
                     _write("x.parquet.parts/manifest.json", '{"seed": 0}')),
                 id="dataset-out-inside-parts"),
    pytest.param(Bad(D, 130, r"^interrupted.*--resume", ("d.parquet",),
                     _raise("assemblyzoo.training.backends.dataset.generate_dataset",
                            _interrupt_in_compiled_code())),
                 id="dataset-interrupted-in-compiled-code"),
    pytest.param(Bad(PD, 130, r"^interrupted; .*--resume to continue", ("pd.json",),
                     _raise("assemblyzoo.training.per_decision_train.train_per_decision",
                            _interrupt_in_compiled_code())),
                 id="train-per-decision-interrupted-in-compiled-code"),
    # -- the console script itself -------------------------------------------------------
    pytest.param(Bad("nope", 2, r"invalid choice: 'nope'"), id="unknown-command"),
    pytest.param(Bad("--bogus run", 2, r"unrecognized arguments: --bogus"),
                 id="unknown-option"),
]


def _digest(path: Path) -> str | None:
    if path.is_dir():
        return "dir:" + ",".join(sorted(str(p.relative_to(path)) for p in path.rglob("*")))
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


@pytest.mark.parametrize("bad", CASES)
def test_cli__bad_input_is_one_line_and_an_exit_code(bad: Bad, tmp_path: Path, capsys,
                                                     monkeypatch, request) -> None:
    monkeypatch.setenv("ASSEMBLYZOO_CACHE", str(tmp_path / "cache"))
    if bad.setup is not None:
        bad.setup(tmp_path, monkeypatch)
    before = {p: _digest(tmp_path / p) for p in bad.untouched}
    argv = [a.replace("{tmp}", str(tmp_path)) for a in bad.argv.split()]
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    # signs of life (assemblyzoo.progress) are not part of the message: at most a "started"
    # line of the work that the bad input stopped, never a "done" line
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(PREFIX)]
    progress = [line for line in err.splitlines() if line.startswith(PREFIX)]
    assert all(line.endswith(")") and ": started" in line for line in progress), err
    assert code == bad.code, err
    if bad.code == 130:
        assert len(lines) == 1 and re.search(bad.names, lines[0]), err
    else:
        assert len(lines) in (1, 2) and lines[0].startswith("error: "), err
        assert re.search(bad.names, lines[0]), err
        assert len(lines) == 1 or lines[1].startswith("hint: "), err
    for p, digest in before.items():
        assert _digest(tmp_path / p) == digest, f"{p} was created or changed"
    log = os.environ.get("ASSEMBLYZOO_CONTRACT_LOG")  # the issue note's table of bad inputs
    if log:
        with open(log, "a") as f:
            f.write(json.dumps({"id": request.node.callspec.id, "argv": bad.argv, "code": code,
                                "message": [ln.replace(str(tmp_path), "{tmp}")
                                            for ln in lines]}) + "\n")


def test_cli__at_least_forty_bad_inputs_over_every_command() -> None:
    from assemblyzoo.cli import COMMANDS

    assert len(CASES) >= 40
    covered = {p.values[0].argv.split()[0] for p in CASES}
    assert set(COMMANDS) <= covered


# -- --debug, bugs, --help --------------------------------------------------------------

def test_cli__debug_shows_the_error_itself(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="give --out"):
        main(["--debug", "render", "chair"])
    with pytest.raises(UsageError, match="give --out"):
        main(["render", "chair", "--debug"])  # after the command too


def test_cli__a_bug_keeps_its_traceback(monkeypatch) -> None:
    def bug(*a: object) -> None:
        raise RuntimeError("a bug")
    monkeypatch.setattr("assemblyzoo.training.experiments.spia_bench.run_benchmark", bug)
    with pytest.raises(RuntimeError, match="a bug"):
        main(["bench", "spia", "--cases", "1", "--workers", "1", "--quiet"])


def test_cli__a_multi_line_message_is_one_line(monkeypatch, capsys) -> None:
    monkeypatch.setattr("assemblyzoo.training.experiments.spia_bench.run_benchmark",
                        lambda *a: (_ for _ in ()).throw(ValueError("first\nsecond")))
    assert main(["bench", "spia", "--cases", "1", "--workers", "1", "--quiet"]) == 2
    assert capsys.readouterr().err == "error: first second\n"


def _leaf_parsers() -> list[tuple[str, object]]:
    from assemblyzoo.cli import _subparsers

    parser = build_parser()
    import argparse

    return [(p.prog, p) for p in _subparsers(parser)
            if not any(isinstance(a, argparse._SubParsersAction) for a in p._actions)]


OTHERS_PARSERS: dict[str, str] = {}


@pytest.mark.parametrize("prog", [
    pytest.param(prog, marks=pending(OTHERS_PARSERS[prog]) if prog in OTHERS_PARSERS else ())
    for prog, _ in _leaf_parsers()])
def test_cli_help__every_option_has_a_help_line_and_its_default(prog: str) -> None:
    parser = dict(_leaf_parsers())[prog]
    formatter = parser._get_formatter()  # type: ignore[attr-defined]
    for action in parser._actions:  # type: ignore[attr-defined]
        name = f"{prog} {action.option_strings or action.dest}"
        assert action.help, f"{name}: no help line"
        if action.default not in (None, False, "==SUPPRESS==") and action.option_strings:
            assert "%(default)" in formatter._get_help_string(action), f"{name}: no default"


# -- strict JSON and provenance ---------------------------------------------------------

def test_write_json__nan_is_null_and_the_version_is_named(tmp_path: Path, capsys) -> None:
    import numpy as np

    from assemblyzoo import __version__
    from assemblyzoo.cli.common import write_json

    out = tmp_path / "r.json"
    write_json({"mean": math.nan, "rows": [1.0, math.inf, np.float64("nan"), np.int64(3)],
                "nested": {"x": -math.inf}}, str(out))
    text = out.read_text()
    assert "NaN" not in text and "Infinity" not in text
    doc = json.loads(text)
    assert doc["mean"] is None and doc["rows"] == [1.0, None, None, 3]
    assert doc["nested"] == {"x": None}
    assert doc["assemblyzoo"]["version"] == __version__
    commit = doc["assemblyzoo"]["commit"]
    assert commit is None or re.fullmatch(r"[0-9a-f]{40}", commit)
    write_json({"a": math.nan}, "-")
    assert json.loads(capsys.readouterr().out)["a"] is None
    assert not list(tmp_path.glob(".*tmp"))  # written atomically, nothing left beside it


# -- embedded MJCF ----------------------------------------------------------------------

PLAN_KEY = ("<keyframe><key name='plan' qpos='0 0 1 1 0 0 0'/></keyframe>")


@pytest.mark.parametrize("body, names", [
    ("<include file='/etc/passwd'/>", "<include>"),
    ("<asset><mesh name='m' file='/etc/passwd'/></asset>", "mesh file="),
    ("<asset><texture name='t' type='cube' fileright='/x.png'/></asset>", "fileright"),
    ("<compiler meshdir='/'/>", "meshdir"),
    ("<extension><plugin plugin='mujoco.sdf.torus'/></extension>", "<extension>"),
])
def test_verify_operation__refuses_mjcf_that_reads_files(body: str, names: str) -> None:
    from assemblyzoo.envs.chair.plan_export import verify_operation

    op = {"name": "op0", "variables": [],
          "mjcf": f"<mujoco>{body}<worldbody/></mujoco>"}
    with pytest.raises(ScenarioError, match=f"operation 'op0'.*{re.escape(names)}"):
        verify_operation(op)


def test_verify_operation__refuses_a_dtd_and_compiles_self_contained_mjcf() -> None:
    from assemblyzoo.envs.chair.plan_export import verify_operation

    dtd = ("<?xml version='1.0'?><!DOCTYPE m [<!ENTITY x SYSTEM 'file:///etc/passwd'>]>"
           "<mujoco><worldbody/></mujoco>")
    with pytest.raises(ScenarioError, match="DTD"):
        verify_operation({"name": "op0", "variables": [], "mjcf": dtd})
    ok = ("<mujoco><worldbody><body name='b'><freejoint/><geom size='0.1'/></body>"
          f"</worldbody>{PLAN_KEY}</mujoco>")
    assert verify_operation({"name": "op0", "variables": [], "mjcf": ok}) == []
