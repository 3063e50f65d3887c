"""``training/per_decision_train.py`` (issue 14 item 5): DAgger's per-decision policy with the
labels on a backend, the same policy as ``dagger`` whatever the workers, and resumable."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3, generate_case
from assemblyzoo.planners.scheduling.spia import spia
from assemblyzoo.policies.per_decision import PerDecisionPolicy, dagger, spia_process
from assemblyzoo.training.backends import LocalBackend
from assemblyzoo.training.datasets.spia_dataset import case_seed
from assemblyzoo.training.per_decision_train import (
    PerDecisionTrainArgs,
    ResumeMismatchError,
    train_per_decision,
)
from tests.conftest import without_progress

ARGS = PerDecisionTrainArgs(cases=3, iterations=2, chunk=1)  # 3 parts per stage


def _model(policy: PerDecisionPolicy) -> dict:
    """What a policy plays: its document without the origin keys (``model_part``)."""
    return PerDecisionPolicy.model_part(policy.to_dict())


class _Interrupt(Exception):
    pass


def _stop_after(n: int):
    """A progress callback that cuts the run short after ``n`` finished chunks."""
    seen = []

    def progress(cases: int) -> None:
        seen.append(cases)
        if len(seen) >= n:
            raise _Interrupt

    return progress


@pytest.fixture(scope="module")
def reference():
    """``dagger`` itself on the same cases, base heuristic the SBS of the 32 fixed ones."""
    cases = [generate_case(ARGS.profile, case_seed(ARGS.seed, ARGS.first_case + c))
             for c in range(ARGS.cases)]
    eff = np.array([[efficiency_eq_5_3(c, r.makespan, r.tool_changes)
                     for r in (spia(c.problem, k) for k in range(32))] for c in cases])
    sbs = int(np.argmax(eff.mean(axis=0)))
    policy, _, added = dagger(spia_process([c.problem for c in cases], base=sbs),
                              range(ARGS.cases), PerDecisionPolicy(base=sbs), ARGS.iterations)
    return _model(policy), sbs, added


@pytest.mark.parametrize("workers", [1, 2])
def test_train_per_decision__same_policy_as_dagger_on_any_number_of_workers(
        reference, workers):
    doc, sbs, added = reference
    policy, summary = train_per_decision(ARGS, LocalBackend(workers))
    assert _model(policy) == doc
    assert summary["sbs_heuristic"] == sbs and summary["rows_per_iteration"] == added
    assert summary["rows"] == sum(added) and summary["out"] is None
    assert summary["backend"] == {"backend": "local", "workers": workers}
    assert summary["resumed_parts"] == 0 and summary["recomputed_parts"] == []


def test_train_per_decision__resume_after_an_interruption_reuses_parts_same_policy(
        reference, tmp_path):
    parts = tmp_path / "pd.json.parts"
    with pytest.raises(_Interrupt):  # the 3 SBS chunks and 2 of iteration 0 are written
        train_per_decision(ARGS, out_dir=parts, progress=_stop_after(5))
    assert json.loads((parts / "manifest.json").read_text())["seed"] == ARGS.seed
    assert len(list(parts.glob("*.npz"))) == 5 and not (parts / "policy.json").exists()
    seen: list[int] = []
    policy, summary = train_per_decision(ARGS, LocalBackend(2), parts, resume=True,
                                         progress=seen.append)
    assert summary["resumed_parts"] == 5 and summary["recomputed_parts"] == []
    assert sum(seen) == ARGS.cases * (ARGS.iterations + 1)  # every case once per stage
    assert _model(policy) == reference[0]
    assert _model(PerDecisionPolicy.load(parts / "policy.json")) == reference[0]
    _, again = train_per_decision(ARGS, out_dir=parts)  # no resume: the parts start afresh
    assert again["resumed_parts"] == 0 and len(list(parts.glob("*.npz"))) == 9


def test_train_per_decision__resume_with_another_seed_refuses_naming_it(tmp_path):
    parts = tmp_path / "x.parts"
    with pytest.raises(_Interrupt):
        train_per_decision(ARGS, out_dir=parts, progress=_stop_after(1))
    other = PerDecisionTrainArgs(cases=3, iterations=2, chunk=1, seed=1)
    with pytest.raises(ResumeMismatchError) as err:
        train_per_decision(other, out_dir=parts, resume=True)
    assert str(err.value) == (f"resume: --seed is 1 here but 0 in {parts / 'manifest.json'}; "
                              f"use another --out or drop --resume")
    assert len(list(parts.glob("*.npz"))) == 1  # nothing was touched


def test_train_per_decision__truncated_and_foreign_parts_are_recomputed_and_reported(
        reference, tmp_path):
    parts, elsewhere = tmp_path / "a.parts", tmp_path / "b.parts"
    train_per_decision(ARGS, out_dir=parts)
    train_per_decision(PerDecisionTrainArgs(cases=1, iterations=1, seed=7), out_dir=elsewhere)
    cut = parts / "it1-0000201-0000202.npz"
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    for name in ("sbs-0000200-0000201.npz", "sbs-0000200-0000201.npz.sha256"):
        # a whole part of another run (seed 7), checksum and all, under this run's name
        shutil.copy(elsewhere / name, parts / name)
    policy, summary = train_per_decision(ARGS, out_dir=parts, resume=True)
    bad = sorted(r.split(":")[0] for r in summary["recomputed_parts"])
    assert bad == ["it1-0000201-0000202.npz", "sbs-0000200-0000201.npz"]
    assert "truncated" in " ".join(summary["recomputed_parts"])
    assert "another run" in " ".join(summary["recomputed_parts"])
    assert summary["resumed_parts"] == 9 - 2
    assert _model(policy) == reference[0]
    _, clean = train_per_decision(ARGS, out_dir=parts, resume=True)  # rewritten intact
    assert clean["recomputed_parts"] == [] and clean["resumed_parts"] == 9


def _cli(*argv: str) -> int:
    from assemblyzoo.cli import main

    return main(["train", "per-decision", "--cases", "3", "--iterations", "2", "--chunk", "1",
                 *argv])


def test_train_per_decision_cli__two_workers_write_the_dagger_policy_and_summary(
        reference, tmp_path, capsys):
    out, js = tmp_path / "pd.json", tmp_path / "summary.json"
    assert _cli("--out", str(out), "--workers", "2", "--json", str(js)) == 0
    assert _model(PerDecisionPolicy.load(out)) == reference[0]
    summary = json.loads(js.read_text())
    assert {"out", "profile", "cases", "first_case", "seed", "sbs_heuristic", "rows",
            "rows_per_iteration", "seconds", "backend", "resumed_parts",
            "recomputed_parts"} <= set(summary)
    assert summary["backend"]["workers"] == 2 and summary["out"] == str(out)
    assert (tmp_path / "pd.json.parts" / "manifest.json").exists()
    assert _cli("--out", str(out), "--resume", "--json", str(js)) == 0
    assert json.loads(js.read_text())["resumed_parts"] == 9
    capsys.readouterr()
    assert _cli("--out", str(out), "--resume", "--seed", "3") == 2
    assert without_progress(capsys.readouterr().err).startswith(
        "error: resume: --seed is 3 here but 0 in ")


@pytest.mark.parametrize("bad, match", [(("--workers", "0"), "--workers"),
                                        (("--cases", "0"), "--cases"),
                                        (("--address", "auto"), "--backend ray")])
def test_train_per_decision_cli__bad_options_are_one_line_errors(tmp_path, bad, match, capsys):
    assert _cli("--out", str(tmp_path / "p.json"), *bad) == 2
    err = capsys.readouterr().err
    lines = err.splitlines()  # error: ... and at most a hint: line
    assert lines[0].startswith("error: ") and match in err and len(lines) <= 2


@pytest.mark.slow
def test_train_per_decision_cli__ray_backend_gives_the_dagger_policy(reference, tmp_path):
    ray = pytest.importorskip("ray")
    out = tmp_path / "ray.json"
    assert _cli("--out", str(out), "--backend", "ray", "--workers", "1") == 0
    assert not ray.is_initialized()  # the cluster the command started is shut down again
    assert _model(PerDecisionPolicy.load(out)) == reference[0]


def test_train_per_decision__expert_iterations_match_the_library_on_any_workers(tmp_path):
    """``--expert-iterations 1`` after one DAgger iteration: the same policy as
    ``expert_iteration`` itself (iteration 0 on SBS labels, then the fortified expert's), on
    one worker or two, and a resumed run of the parts gives it again."""
    from assemblyzoo.policies.expert_iteration import expert_iteration

    args = PerDecisionTrainArgs(cases=2, iterations=1, expert_iterations=1, chunk=1)
    cases = [generate_case(args.profile, case_seed(args.seed, args.first_case + c))
             for c in range(args.cases)]
    one, summary = train_per_decision(args, LocalBackend(1), out_dir=tmp_path / "p")
    sbs = summary["sbs_heuristic"]
    lib = expert_iteration([c.problem for c in cases], lambda: PerDecisionPolicy(base=sbs), sbs,
                           iterations=2)
    assert _model(one) == _model(lib.final)
    assert summary["rows_per_iteration"] == lib.rows_added
    assert summary["expert_iterations"] == 1 and summary["learner"] == "extra-trees"
    assert sorted(p.name.split("-")[0] for p in (tmp_path / "p").glob("*.npz")) == [
        "ei0", "ei0", "it0", "it0", "sbs", "sbs"]
    two, _ = train_per_decision(args, LocalBackend(2))
    again, resumed = train_per_decision(args, out_dir=tmp_path / "p", resume=True)
    assert _model(two) == _model(one) == _model(again) and resumed["resumed_parts"] == 6


def test_train_per_decision__neural_learner_writes_a_neural_file_that_plays(tmp_path):
    from assemblyzoo.policies.per_decision_files import load_per_decision_policy

    args = PerDecisionTrainArgs(cases=2, iterations=1, chunk=1, learner="neural")
    policy, summary = train_per_decision(args, policy_path=tmp_path / "n.json")
    back = load_per_decision_policy(tmp_path / "n.json")
    assert type(back).__name__ == "NeuralPerDecisionPolicy" and summary["learner"] == "neural"
    case = generate_case(args.profile, case_seed(args.seed, 0))
    assert back.play(case.problem)[1] == policy.play(case.problem)[1]
    with pytest.raises(ValueError, match="learner"):
        PerDecisionTrainArgs(learner="forest")


def test_train_per_decision__validation_keeps_the_best_iterate_and_resumes_parts(tmp_path):
    """With validation cases every iterate plays the cases after the training ones; the
    policy returned is the best of them (the earliest on a tie) and scores that best there;
    the parts do not depend on the validation cases, so a run without them resumes them."""
    from dataclasses import replace

    from assemblyzoo.training.per_decision_train import validation_chunk

    args = replace(ARGS, iterations=3, validation_cases=3)
    out = tmp_path / "parts"
    policy, summary = train_per_decision(args, out_dir=out)
    v = summary["validation"]
    scores = v["efficiency_per_iteration"]
    assert v["cases"] == 3 and v["first_case"] == ARGS.first_case + ARGS.cases
    assert len(scores) == 3 and v["chosen_iteration"] == 1 + int(np.argmax(scores))
    task = (args.profile, args.seed, v["first_case"], v["first_case"] + 3, args.rung)
    assert float(np.mean(validation_chunk(task, policy.to_dict()))) == pytest.approx(
        max(scores))
    last, again = train_per_decision(replace(args, validation_cases=0), out_dir=out,
                                     resume=True)
    assert again["resumed_parts"] > 0 and again["validation"] is None
    if v["chosen_iteration"] == 3:
        assert _model(last) == _model(policy)
    assert policy.origin is not None and policy.origin.n_cases == ARGS.cases
