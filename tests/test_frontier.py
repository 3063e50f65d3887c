"""The leftover method table (training/leftover_methods.py) and ``bench frontier`` (issue 22).

The table must give what the old entry points give on the mock wing (rung S), every method's
schedule must keep separation and drill every task once on rungs S and M, no method may beat a
proven optimum, hinted CP-SAT is never worse than its hint, the JSON has its keys and a bad
input is one ``error:`` line and exit 2 before any work."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.errors import CheckFailed
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.planners.scheduling.timeline import TASK
from assemblyzoo.progress import PREFIX
from assemblyzoo.training.leftover_methods import (
    KINDS,
    Method,
    method_context,
    methods_for,
    run_methods,
    schedule_problems,
)
from tests.policy_files import per_decision_doc


@functools.cache
def held_out(rung: str, c: int = 0):  # noqa: ANN201  (a LeftoverCase)
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.training.datasets.spia_dataset import case_seed

    return rung_case(rung, "ch5-1", case_seed(0, c))


def _efficiency(case, result) -> float:  # noqa: ANN001
    from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3

    return efficiency_eq_5_3(case, result.makespan, result.tool_changes)


# -- the table ----------------------------------------------------------------------------

def test_methods_for__names_every_entry_once_in_kind_order() -> None:
    table = methods_for([1, 10], [64], ["a/p1.json"])
    names = [m.name for m in table]
    assert names[:2] == ["baseline", "fixed-0"] and names[N_HEURISTICS] == "fixed-31"
    assert names[N_HEURISTICS + 1:] == ["sbs", "vbs", "rollout", "rollout@64", "policy:p1",
                                        "cpsat@1s", "cpsat@10s", "cpsat-hinted@1s",
                                        "cpsat-hinted@10s"]
    assert [m.kind for m in table if m.kind != "fixed"] == [
        "baseline", "sbs", "vbs", "rollout", "rollout", "policy", "cpsat", "cpsat",
        "cpsat-hinted", "cpsat-hinted"]
    assert {m.kind for m in table} == set(KINDS) - {"sb3"}  # sb3: bench per-decision only
    assert table[-1].budget == 10.0 and table[N_HEURISTICS + 4].budget == 64


@pytest.mark.parametrize("args, match", [
    (([0], [], []), "CP-SAT limit"), (([1], [0], []), "rollout budget"),
    (([1, 1.0], [], []), "cpsat@1s"), (([], [], ["a/p.json", "b/p.json"]), "policy:p")])
def test_methods_for__refuses_bad_limits_budgets_and_twin_names(args, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        methods_for(*args)


def test_method_table__equals_the_old_entry_points_on_rung_s() -> None:
    from assemblyzoo.envs.wing.spia_case import baseline_schedule
    from assemblyzoo.planners.scheduling.rollout import RolloutParams, rollout
    from assemblyzoo.planners.scheduling.spia import spia
    from assemblyzoo.policies.per_decision import PerDecisionPolicy

    case, sbs = held_out("S"), 9
    doc = per_decision_doc()
    ctx = method_context("S", sbs, {"policy:p": doc})
    table = [m for m in methods_for([], [8], ["p.json"]) if m.kind != "cpsat"]
    got = run_methods(case, table, ctx)
    fixed = [_efficiency(case, spia(case.problem, k)) for k in range(N_HEURISTICS)]
    for k in range(N_HEURISTICS):
        assert got[f"fixed-{k}"].efficiency == fixed[k]
    assert got["sbs"].efficiency == fixed[sbs]
    assert got["vbs"].efficiency == max(fixed)
    assert got["baseline"].efficiency == baseline_schedule(case).efficiency
    for name, budget in (("rollout", None), ("rollout@8", 8)):
        old = rollout(case.problem, RolloutParams(base=sbs, budget=budget)).result
        assert got[name].efficiency == _efficiency(case, old)
        assert got[name].makespan == float(old.makespan.max())
    old = PerDecisionPolicy.from_dict(doc).play(case.problem)[0]
    assert got["policy:p"].efficiency == _efficiency(case, old)
    for r in got.values():
        assert r.ms > 0 and r.lower_bound is None and r.proven is None
        assert r.efficiency == _efficiency(case, r.schedule)


def _covered_once(case, timelines) -> bool:  # noqa: ANN001
    drilled = np.sort(np.concatenate([t.task[t.kind == TASK] for t in timelines]))
    return bool(np.array_equal(drilled, np.arange(len(case.cities))))


def _every_method(rung: str) -> list[str]:
    """What is wrong with every method's schedule of held-out case 0 of ``rung`` (empty:
    nothing): separation, each task once, no makespan below a bound or a proof, the hinted
    CP-SAT never worse than its hint."""
    from assemblyzoo.planners.scheduling.separation import separation_violations
    from assemblyzoo.planners.scheduling.spia import spia

    case = held_out(rung)
    table = methods_for([1], [8], ["p.json"])
    got = run_methods(case, table, method_context(rung, 5, {"policy:p": per_decision_doc()}))
    wrong = [] if list(got) == [m.name for m in table] else ["methods out of table order"]
    for name, r in got.items():
        if separation_violations(r.schedule.timelines, case.problem.threshold):
            wrong.append(f"{name}: separation")
        if not _covered_once(case, r.schedule.timelines):
            wrong.append(f"{name}: coverage")
        wrong += [f"{name}: {p}" for p in schedule_problems(case, r.schedule)]
    proofs = [r.makespan for r in got.values() if r.proven]
    bound = max(r.lower_bound for r in got.values() if r.lower_bound is not None)
    for name, r in got.items():
        if r.makespan < bound - 1e-6 or (proofs and r.makespan < min(proofs) - 1e-6):
            wrong.append(f"{name}: below a bound or a proven optimum")
    hint = float(spia(case.problem, 5).makespan.max())
    if got["cpsat-hinted@1s"].makespan > hint + 1e-6:
        wrong.append("cpsat-hinted@1s: worse than its hint")
    if got["cpsat-hinted@1s"].proven is None or not got["cpsat@1s"].lower_bound:
        wrong.append("CP-SAT without a proof flag or a bound")
    return wrong


def test_every_method__keeps_separation_drills_each_task_once_on_rung_s() -> None:
    assert _every_method("S") == []


@pytest.mark.slow
def test_every_method__keeps_separation_drills_each_task_once_on_rung_m() -> None:
    assert _every_method("M") == []


def test_schedule_problems__names_a_missed_task_and_a_twice_drilled_one() -> None:
    from dataclasses import replace

    from assemblyzoo.training.leftover_methods import LeftoverSchedule

    case = held_out("S")
    r = Method("fixed-3", "fixed", heuristic=3).run(case, method_context("S", 3))
    t0 = r.schedule.timelines[0]
    first = int(np.flatnonzero(t0.kind == TASK)[0])
    task = t0.task.copy()
    task[first] = int(r.schedule.timelines[1].task[r.schedule.timelines[1].kind == TASK][0])
    broken = LeftoverSchedule((replace(t0, task=task), *r.schedule.timelines[1:]),
                              r.schedule.makespan, r.schedule.tool_changes)
    problems = schedule_problems(case, broken)
    assert any("never drilled" in p for p in problems)
    assert any("more than once" in p for p in problems)


# -- the bench's statistics and checks ------------------------------------------------------

def test_pareto_set__keeps_what_nothing_beats_on_both_axes() -> None:
    from assemblyzoo.training.experiments.frontier_stats import pareto_set

    points = {"slow-good": (0.9, 1000.0), "fast-bad": (0.5, 1.0), "dominated": (0.5, 2.0),
              "twin-a": (0.7, 10.0), "twin-b": (0.7, 10.0), "worse": (0.6, 10.0)}
    assert pareto_set(points) == ["slow-good", "fast-bad", "twin-a", "twin-b"]


def test_check_bounds__a_makespan_below_a_proven_optimum_is_a_check_failure() -> None:
    from assemblyzoo.training.experiments.frontier_bench import CaseRow, Score
    from assemblyzoo.training.experiments.frontier_stats import check_bounds

    table = methods_for([1], [], [])
    ok = {m.name: Score(0.5, 100.0, 1.0, None, None) for m in table}
    ok["cpsat@1s"] = Score(0.6, 90.0, 1.0, 90.0, True)
    ok["cpsat-hinted@1s"] = Score(0.6, 90.0, 1.0, 90.0, True)
    check_bounds("here", [CaseRow(0, 1, 30, ok)], table)
    bad = dict(ok, sbs=Score(0.7, 80.0, 1.0, None, None))
    with pytest.raises(CheckFailed, match="sbs's makespan 80.000 s is below"):
        check_bounds("here", [CaseRow(0, 1, 30, bad)], table)
    twins = dict(ok, **{"cpsat-hinted@1s": Score(0.6, 95.0, 1.0, 95.0, True)})
    with pytest.raises(CheckFailed, match="different optima"):
        check_bounds("here", [CaseRow(0, 1, 30, twins)], table)


def test_rung_single_best__is_the_best_mean_of_the_fixed_methods_on_the_training_cases(
        ) -> None:
    from assemblyzoo.envs.wing.ladder import rung_case
    from assemblyzoo.policies.single_best import SingleBest
    from assemblyzoo.training.backends import LocalBackend
    from assemblyzoo.training.datasets.spia_dataset import case_seed
    from assemblyzoo.training.experiments.frontier_bench import FrontierArgs, rung_single_best

    args = FrontierArgs(rungs=("S",), cases=2, train_cases=3)
    got = rung_single_best(args, LocalBackend(1))[("S", "ch5-1")]
    fixed = [m for m in methods_for() if m.kind == "fixed"]
    ctx = method_context("S", 0)
    eff = [[m.run(rung_case("S", "ch5-1", case_seed(0, c)), ctx).efficiency for m in fixed]
           for c in range(2, 5)]  # training cases follow the held-out ones
    assert got.heuristic == SingleBest.of(np.array(eff), "ch5-1", 0, 2).heuristic
    assert got.first_case == 2 and got.n_cases == 3 and got.seed == 0
    assert np.allclose(got.mean_efficiencies, np.mean(eff, axis=0))


# -- the command ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def frontier_json(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    tmp = tmp_path_factory.mktemp("frontier")
    (tmp / "pol.json").write_text(json.dumps(per_decision_doc()))
    out, plots = tmp / "f.json", tmp / "plots"
    code = main(["bench", "frontier", "--rungs", "S,M", "--profiles", "ch5-1", "--cases", "2",
                 "--train-cases", "2", "--cpsat-limits", "1", "--rollout-budgets", "8",
                 "--policy", str(tmp / "pol.json"), "--workers", "1", "--json", str(out),
                 "--plot", str(plots), "--quiet"])
    assert code == 0
    return json.loads(out.read_text()), plots


@pytest.mark.slow
def test_bench_frontier__json_has_its_keys(frontier_json: tuple[dict, Path]) -> None:
    doc, plots = frontier_json
    assert set(doc["rungs"]) == {"S", "M"}
    for rung in ("S", "M"):
        block = doc["rungs"][rung]["ch5-1"]
        assert block["tasks_mean"] > 0 and 0 <= block["optimum"]["proven_fraction"] <= 1
        assert set(block["methods"]) == set(doc["meta"]["methods"])
        for m in block["methods"].values():
            assert set(m) == {"efficiency_mean", "efficiency_ci95", "ms_per_case_median",
                              "gap_to_bound_mean"}
            assert m["gap_to_bound_mean"] >= -1e-9
        assert block["pareto"] and set(block["pareto"]) <= set(block["methods"])
        assert "policy:pol" in block["methods"] and "cpsat-hinted@1s" in block["methods"]
        assert (plots / f"frontier_{rung}.png").is_file()
    assert set(doc["cost_exponents"]) == {"spia", "rollout", "cpsat_first_proof"}
    assert doc["meta"]["args"]["cases"] == 2 and "commit" in doc["meta"]


@pytest.mark.slow
def test_bench_frontier__no_method_above_the_vbs_of_fixed_heuristics_is_a_fixed_one(
        frontier_json: tuple[dict, Path]) -> None:
    doc, _ = frontier_json
    for block in (b["ch5-1"] for b in doc["rungs"].values()):
        eff = block["per_case"]["efficiency"]
        for c in range(block["cases"]):
            assert eff["vbs"][c] == max(eff[f"fixed-{k}"][c] for k in range(N_HEURISTICS))
            assert eff["sbs"][c] == eff[f"fixed-{block['sbs']['heuristic']}"][c]
            assert eff["rollout"][c] >= eff["sbs"][c] - 1e-12  # fortified: never below base


def _bad_file(tmp: Path) -> list[str]:
    (tmp / "junk.json").write_text("{not json")
    return ["--policy", str(tmp / "junk.json")]


def _twin_stems(tmp: Path) -> list[str]:
    for sub in ("a", "b"):
        (tmp / sub).mkdir()
        (tmp / sub / "p.json").write_text(json.dumps(per_decision_doc()))
    return ["--policy", str(tmp / "a" / "p.json"), "--policy", str(tmp / "b" / "p.json")]


def _plot_is_a_file(tmp: Path) -> list[str]:
    (tmp / "plots").write_text("x")
    return ["--plot", str(tmp / "plots")]


@pytest.mark.parametrize("extra, names", [
    (lambda t: ["--rungs", "S,Q"], r"--rungs: unknown rung 'Q'"),
    (lambda t: ["--rungs", "S,S"], r"--rungs: each rung once"),
    (lambda t: ["--profiles", "ch4-1"], r"--profiles: unknown Ch\. 5 profile"),
    (lambda t: ["--cpsat-limits", "1,,10"], r"--cpsat-limits: expected a comma-separated"),
    (lambda t: ["--cpsat-limits", "0"], r"--cpsat-limits: a limit is a number of seconds > 0"),
    (lambda t: ["--cpsat-limits", "ten"], r"--cpsat-limits: expected seconds"),
    (lambda t: ["--cpsat-limits", "1,1.0"], r"--cpsat-limits: each limit once"),
    (lambda t: ["--rollout-budgets", "0"], r"--rollout-budgets: a budget is >= 1"),
    (lambda t: ["--policy", str(t / "none.json")], r"--policy: .*none\.json: no such file"),
    (_bad_file, r"--policy .*junk\.json: not a per-decision policy file"),
    (_twin_stems, r"another file has the stem 'p'"),
    (_plot_is_a_file, r"--plot .*plots is a file, not a folder"),
], ids=["unknown-rung", "twice-rung", "ch4-profile", "empty-limit", "zero-limit", "word-limit",
        "twice-limit", "zero-budget", "missing-policy", "junk-policy", "twin-stems",
        "plot-is-a-file"])
def test_bench_frontier__bad_input_is_one_error_line_and_exit_2(extra, names: str,
                                                                 tmp_path: Path, capsys,
                                                                 monkeypatch) -> None:
    import re

    def no_work(*a: object, **k: object) -> None:
        raise AssertionError("the bench ran on a bad input")

    monkeypatch.setattr("assemblyzoo.training.experiments.frontier_bench.run_benchmark",
                        no_work)
    out = tmp_path / "f.json"
    code = main(["bench", "frontier", "--cases", "1", "--json", str(out), *extra(tmp_path)])
    stdout, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(PREFIX)]
    assert code == 2 and "Traceback" not in stdout + err, err
    assert len(lines) in (1, 2) and lines[0].startswith("error: "), err
    assert len(lines) == 1 or lines[1].startswith("hint: "), err
    assert re.search(names, lines[0]), err
    assert not out.exists()


# -- resuming (--parts, --resume) -----------------------------------------------------------

FAST = ["bench", "frontier", "--rungs", "S", "--cases", "3", "--chunk", "1", "--train-cases",
        "2", "--cpsat-limits", "1", "--rollout-budgets", "8", "--workers", "1", "--quiet"]
OF_THE_RUN = ("seconds", "resumed_parts", "recomputed_parts")  # meta of the run itself


def _frontier(tmp: Path, name: str, *extra: str) -> dict:
    out = tmp / f"{name}.json"
    assert main([*FAST, "--parts", str(tmp / "parts"), "--json", str(out), *extra]) == 0
    doc = json.loads(out.read_text())
    return {**doc, "meta": {k: v for k, v in doc["meta"].items() if k not in OF_THE_RUN}}


def _without_ms(doc: dict) -> dict:
    """``doc`` without what the ms of a recomputed chunk change (a fresh run re-times it)."""
    block = doc["rungs"]["S"]["ch5-1"]
    methods = {k: {f: v for f, v in m.items() if f != "ms_per_case_median"}
               for k, m in block["methods"].items()}
    per_case = {k: v for k, v in block["per_case"].items() if k != "ms"}
    kept = {k: v for k, v in block.items() if k not in ("methods", "per_case", "pareto")}
    return {"rungs": {**kept, "methods": methods, "per_case": per_case}, "meta": doc["meta"],
            "cost_exponent_cases": doc["cost_exponent_cases"]}


def test_bench_frontier__resume_recomputes_only_the_missing_chunk(tmp_path: Path,
                                                                   monkeypatch) -> None:
    from assemblyzoo.training.experiments import frontier_bench

    first = _frontier(tmp_path, "first")
    (tmp_path / "parts" / "held-out-S-ch5-1-0000001-0000002.json").unlink()
    ran: list[tuple[int, int]] = []
    chunk = frontier_bench._held_out_chunk

    def counted(task):  # noqa: ANN001, ANN202
        ran.append(task[6:8])
        return chunk(task)

    def no_sbs(*a: object, **k: object) -> None:
        raise AssertionError("the SBS was recomputed, not read from its part")

    monkeypatch.setattr(frontier_bench, "_held_out_chunk", counted)
    monkeypatch.setattr("assemblyzoo.training.single_best.single_best", no_sbs)
    resumed = _frontier(tmp_path, "resumed", "--resume")
    assert ran == [(1, 2)]
    assert _without_ms(resumed) == _without_ms(first)
    ms, ms0 = (d["rungs"]["S"]["ch5-1"]["per_case"]["ms"] for d in (resumed, first))
    assert all(ms[k][c] == ms0[k][c] for k in ms for c in (0, 2))  # the stored rows' own ms
    ran.clear()
    assert _frontier(tmp_path, "again", "--resume") == resumed and ran == []


def test_bench_frontier__resume_of_other_options_is_refused_with_exit_2(tmp_path: Path,
                                                                        capsys) -> None:
    from assemblyzoo.training.experiments.frontier_bench import FrontierArgs
    from assemblyzoo.training.experiments.frontier_parts import identity

    parts = tmp_path / "parts"
    parts.mkdir()
    other = FrontierArgs(rungs=("S",), cases=3, seed=7, train_cases=2, cpsat_limits=(1.0,),
                         rollout_budgets=(8,))  # the FAST run of another seed
    manifest = json.dumps({**identity(other), "git_commit": None})
    (parts / "manifest.json").write_text(manifest)
    code = main([*FAST, "--parts", str(parts), "--resume", "--json", str(tmp_path / "f.json")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert err.startswith("error: resume: --seed is 0 here but 7 in "), err
    assert "use another --parts or drop --resume" in err
    assert (parts / "manifest.json").read_text() == manifest
    assert not (tmp_path / "f.json").exists()


def test_bench_frontier__resume_without_parts_is_exit_2(tmp_path: Path, capsys) -> None:
    code = main([*FAST, "--resume", "--json", str(tmp_path / "f.json")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: --resume needs --parts DIR"), err


# -- --merge: one frontier from the parts of separate runs ----------------------------------

MERGE_RUN = ["bench", "frontier", "--cases", "2", "--train-cases", "2", "--cpsat-limits", "0.5",
             "--rollout-budgets", "4", "--quiet"]


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, dict]:
    """Rung S ch5-1 and rung S ch5-2, each its own run with its own parts folder."""
    tmp = tmp_path_factory.mktemp("merge")
    docs = []
    for profile in ("ch5-1", "ch5-2"):
        out = tmp / f"{profile}.json"
        assert main([*MERGE_RUN, "--rungs", "S", "--profiles", profile, "--parts",
                     str(tmp / profile), "--json", str(out)]) == 0
        docs.append(json.loads(out.read_text()))
    return tmp, docs[0], docs[1]


def test_bench_frontier_merge__each_block_as_its_run_gave_it_exponents_over_all(
        two_runs: tuple[Path, dict, dict]) -> None:
    from assemblyzoo.training.experiments.frontier_bench import CaseRow, Score, _cost_exponents
    from assemblyzoo.training.scale import growth_exponent

    tmp, one, two = two_runs
    out = tmp / "merged.json"
    assert main(["bench", "frontier", "--merge", str(tmp / "ch5-1"), str(tmp / "ch5-2"),
                 "--json", str(out), "--quiet"]) == 0
    merged = json.loads(out.read_text())
    assert merged["rungs"]["S"] == {"ch5-1": one["rungs"]["S"]["ch5-1"],
                                    "ch5-2": two["rungs"]["S"]["ch5-2"]}
    rows = []
    for doc, p in ((one, "ch5-1"), (two, "ch5-2")):
        pc = doc["rungs"]["S"][p]["per_case"]
        for i, tasks in enumerate(pc["tasks"]):
            scores = {k: Score(pc["efficiency"][k][i], 0.0, pc["ms"][k][i], None, None)
                      for k in pc["ms"]}
            rows.append(CaseRow(i, 0, tasks, scores))
    want = _cost_exponents(rows, [], growth_exponent)[0]  # SPIA's and the rollout's ms
    assert merged["cost_exponents"]["spia"] == pytest.approx(want["spia"])
    assert merged["cost_exponents"]["rollout"] == pytest.approx(want["rollout"])
    assert merged["cost_exponent_cases"]["spia"] == 4
    assert [m["folder"] for m in merged["meta"]["merged_from"]] == [str(tmp / "ch5-1"),
                                                                   str(tmp / "ch5-2")]


@pytest.mark.parametrize("case", ["twice", "unfinished", "other-limits", "with-rungs", "none"])
def test_bench_frontier_merge__refuses_with_one_line_and_exit_2(
        two_runs: tuple[Path, dict, dict], tmp_path: Path, capsys, case: str) -> None:
    import shutil

    tmp, _, _ = two_runs
    a, b = tmp / "ch5-1", tmp_path / "copy"
    shutil.copytree(tmp / "ch5-2", b)
    folders, extra, want = [str(a), str(b)], [], ""
    if case == "twice":
        folders, want = [str(a), str(a)], "is in an earlier folder too"
    elif case == "unfinished":
        next(b.glob("held-out-*.json")).unlink()
        want = "is unfinished or damaged at cases"
    elif case == "other-limits":
        manifest = json.loads((b / "manifest.json").read_text())
        (b / "manifest.json").write_text(json.dumps({**manifest, "cpsat_limits": [2.0]}))
        want = "its cpsat limits differs from"
    elif case == "with-rungs":
        extra, want = ["--rungs", "M"], "--rungs does not apply with --merge"
    else:
        folders, want = [str(tmp_path / "nothing")], "no readable manifest.json"
    code = main(["bench", "frontier", "--merge", *folders, *extra, "--json",
                 str(tmp_path / "m.json"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) <= 2, err
    assert want in err, err
    assert not (tmp_path / "m.json").exists()
