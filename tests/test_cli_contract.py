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
                    "d_ee": 2.0, "alpha": 1.5, "holes": []},
           "tasks": [], "robots": robots, "metrics": {}}
    (tmp / "clash.json").write_text(json.dumps(doc))


def pending(owner: str) -> pytest.MarkDecorator:
    return pytest.mark.xfail(strict=False, reason=f"pending {owner}")


D = "dataset spia --cases 5 --out {tmp}/d.parquet"
PD = "train per-decision --cases 3 --iterations 1 --chunk 1 --out {tmp}/pd.json"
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
