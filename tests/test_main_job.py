"""The main job end to end on a tiny size (issue 9): the report's files and its numbers."""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from assemblyzoo.policies.evaluation import train_test_split_indices
from assemblyzoo.progress import PREFIX
from assemblyzoo.training.main_job import (
    STAGES,
    MainJobArgs,
    format_summary,
    preset_args,
    run_main_job,
)

#: minutes of CPU in all; ``make test`` runs them (``-m "not slow"`` skips them)
pytestmark = pytest.mark.slow

FIGURES = ("efficiency.png", "gantt.png", "allocation.png", "cell.png", "selector_map.png",
           "selector_map_axis_aligned.png", "selector_map_forest.png")


@pytest.fixture(scope="module")
def job_and_log(tmp_path_factory):
    """The main job on two worker processes with signs of life on (stderr captured: not a
    terminal, so one line per stage)."""
    out = tmp_path_factory.mktemp("runs") / "main"
    args = MainJobArgs(cases=20, seed=3, out=str(out), workers=2, folds=2, progress=True,
                       per_decision_cases=4, per_decision_train_cases=6,
                       per_decision_rl_steps=128, per_decision_optimum_cases=2,
                       per_decision_optimum_limit=1.0)
    log = io.StringIO()
    with contextlib.redirect_stderr(log):
        result = run_main_job(args)
    return (args, result), log.getvalue()


@pytest.fixture(scope="module")
def job(job_and_log):
    return job_and_log[0]


def test_main_job__off_a_terminal_prints_a_line_when_each_stage_starts_and_ends(
        job_and_log) -> None:
    _, log = job_and_log
    lines = log.splitlines()
    for i, name in enumerate(STAGES, start=1):
        head = f"{PREFIX} main job {i}/{len(STAGES)} {name}: "
        assert f"{head}started" in "\n".join(lines), name
        assert any(x.startswith(f"{head}done in ") for x in lines), name
    assert any(x.startswith(f"{PREFIX} main job 1/{len(STAGES)} dataset: done in ") and
               x.endswith("20/20 cases") for x in lines)


def test_main_job__summary_states_the_per_decision_headline(job) -> None:
    args, result = job
    head = result["headline"]["per_decision"]
    assert sorted(head) == ["ch5-1", "ch5-2"]
    for profile, h in head.items():
        r = result["per_decision"]["profiles"][profile]
        for k, m in h["methods"].items():
            on = r["optimum"]["methods"] if k == "optimum" else r["methods"]  # its own cases
            assert m["efficiency_mean"] == on[k]["efficiency_mean"]
            assert m["efficiency_ci95"] > 0
        assert "optimum" not in r["methods"]  # never beside means over every case
        same = r["optimum"]["method_efficiency_mean"]
        assert h["methods"]["sbs"]["gap_to_optimum"] == pytest.approx(
            same["optimum"] - same["sbs"])
        assert h["methods"]["optimum"]["gap_to_optimum"] == 0
    text = format_summary(result)
    assert "Per-decision ch5-1 (4 held-out cases; CP-SAT on 2" in text
    assert "CP-SAT (its 2 cases)" in text
    assert f"SBS (id {head['ch5-1']['sbs_heuristic']})" in text
    md = (Path(args.out) / "report.md").read_text()
    summary = md[md.index("## Summary"):md.index("## ", md.index("## Summary") + 3)]
    assert "Per-decision" in summary and "CP-SAT" in summary


def test_preset_args__paper_sizes_and_overrides() -> None:
    quick, paper = preset_args("quick"), preset_args("paper", seed=7, cases=None)
    assert quick == replace(MainJobArgs(), preset="quick")
    assert (paper.cases, paper.per_decision_cases, paper.per_decision_rl_steps) == (
        1000, 200, 40_000)
    assert paper.seed == 7 and paper.preset == "paper"
    assert preset_args("paper", cases=50).cases == 50
    with pytest.raises(ValueError, match="preset"):
        preset_args("huge")


def test_main_job__writes_the_report_files(job) -> None:
    args, _ = job
    out = Path(args.out)
    for name in ("report.html", "report.md", "results.json", "dataset.parquet",
                 "manifest.json"):
        assert (out / name).stat().st_size > 0, name
    for name in FIGURES:
        data = (out / "figures" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
    page = (out / "report.html").read_text()
    for name in FIGURES:
        assert f'src="figures/{name}"' in page
    assert "<script" not in page


def test_main_job__numbers_agree_with_the_dataset(job) -> None:
    args, result = job
    out = Path(args.out)
    frame = pd.read_parquet(out / "dataset.parquet")
    assert list(frame["case"]) == list(range(20))
    saved = json.loads((out / "results.json").read_text())
    assert saved["headline"] == result["headline"]
    eff = frame[[f"eff_{k:02d}" for k in range(32)]].to_numpy()
    h = saved["headline"]
    assert h["baseline_mean"] == pytest.approx(frame["baseline_efficiency"].mean())
    assert h["spia_avg_mean"] == pytest.approx(eff.mean())
    assert h["top_heuristic_id"] == int(np.argmax(eff.mean(axis=0)))
    train, test = train_test_split_indices(20, random_state=3)
    sbs = int(np.argmax(eff[train].mean(axis=0)))
    assert h["test_sbs"] == pytest.approx(eff[test, sbs].mean())
    assert h["test_vbs"] == pytest.approx(eff[test].max(axis=1).mean())
    assert h["test_sbs"] <= h["test_vbs"]
    ex = saved["example"]
    row = frame.loc[frame["case"] == ex["case"]].iloc[0]
    assert ex["case"] in test
    assert ex["chosen_efficiency"] == pytest.approx(row[f"eff_{ex['heuristic_id']:02d}"])
    md = (out / "report.md").read_text()
    assert f"{100 * h['baseline_mean']:.1f}" in md
    assert f"{100 * h['test_vbs']:.2f}" in md
    assert saved["table_5_4"]["separation_violations"] == 0


def test_main_job__resume_reuses_finished_stages(job, monkeypatch) -> None:
    args, result = job
    import assemblyzoo.training.backends.dataset as ds
    import assemblyzoo.training.experiments.selection_bench as sb
    import assemblyzoo.training.main_job as mj

    def fail(*a, **k):
        raise AssertionError("a finished stage ran again")

    monkeypatch.setattr(ds, "generate_dataset", fail)
    monkeypatch.setattr(sb, "select_and_score", fail)
    monkeypatch.setattr(mj, "fidelity_stage", fail)
    monkeypatch.setattr(mj, "per_decision_stage", fail)
    again = run_main_job(replace(args, resume=True, render=False, progress=False))
    assert again["headline"] == result["headline"]
    assert again["example"] == result["example"]
    assert again["per_decision"] == result["per_decision"]
    assert again["resumed_stages"] == ["dataset", "selection", "fidelity", "per_decision",
                                       "frontier"]


def test_main_job__resume_refuses_another_configuration(job) -> None:
    args, _ = job
    with pytest.raises(ValueError, match="--resume"):
        run_main_job(replace(args, resume=True, seed=4))


def test_main_job__rejects_too_few_cases(tmp_path) -> None:
    with pytest.raises(ValueError, match="cases"):
        run_main_job(MainJobArgs(cases=5, out=str(tmp_path / "x")))


def test_main_job__fidelity_tables_of_both_profiles_beside_the_thesis(job) -> None:
    """Tables 5.4-5.5 of ch5-1 and ch5-2 with 95 % intervals around the dataset's means,
    both R^2 definitions, and no method above the CP-SAT ceiling's cases."""
    args, result = job
    out = Path(args.out)
    fid = result["fidelity"]
    assert sorted(fid["profiles"]) == ["ch5-1", "ch5-2"]
    other = pd.read_parquet(out / "dataset_ch5-2.parquet")
    for profile, frame in (("ch5-1", pd.read_parquet(out / "dataset.parquet")),
                           ("ch5-2", other)):
        r = fid["profiles"][profile]
        base = frame["baseline_efficiency"].to_numpy()
        b = r["table_5_4"]["baseline"]
        half = 1.959964 * base.std(ddof=1) / np.sqrt(len(base))
        assert b["efficiency_mean"] == pytest.approx(base.mean())
        assert b["ci95_low"] == pytest.approx(base.mean() - half)
        assert b["ci95_high"] == pytest.approx(base.mean() + half)
        assert r["table_5_5"]["r2_pooled"] <= 1 and r["table_5_5"]["r2_mean"] <= 1
        eff = frame[[f"eff_{k:02d}" for k in range(32)]].to_numpy()
        ceiling = r["ceiling"]
        assert ceiling["proven_fraction"] > 0
        vbs = eff[:ceiling["cases"]].max(axis=1)
        assert np.all(vbs <= np.array(ceiling["per_case"]) + 1e-9)
    md = (out / "report.md").read_text()
    assert "Seed B fidelity" in md and "Why we differ (Table 5.4)" in md
    assert "95 % CI" in md and "pooled R²" in md


def test_main_job__per_decision_section_with_curve_and_gantt(job) -> None:
    args, result = job
    stage = result["per_decision"]
    assert list(stage["profiles"]) == [args.profile, "ch5-2"]
    for pd_ in stage["profiles"].values():
        assert pd_["config"]["cases"] == 4 and pd_["config"]["train_cases"] == 6
        m = pd_["methods"]
        assert m["rollout"]["efficiency_mean"] >= m["sbs"]["efficiency_mean"] - 1e-12
        assert m["vbs"]["efficiency_mean"] >= m["sbs"]["efficiency_mean"] - 1e-12
        assert m["learned_rl"] is not None and pd_["optimum"]["cases"] == 2
        curve = pd_["learning_curve"]  # 3 DAgger iterations, then the default expert one
        assert [(c["iteration"], c["kind"]) for c in curve] == [
            (1, "dagger"), (2, "dagger"), (3, "dagger"), (4, "expert")]
        # the experts of the last DAgger policy and of the expert iteration's (fortified:
        # never below the policy each is built on); earlier iterates are scored alone
        assert ["expert_efficiency_mean" in c for c in curve] == [False, False, True, True]
        for c in curve[2:]:
            assert c["expert_efficiency_mean"] >= c["efficiency_mean"] - 1e-12
    out = Path(args.out)
    for name in ("per_decision_gantt.png", "per_decision_curve_ch5-1.png",
                 "per_decision_curve_ch5-2.png"):
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG"
    assert "then 1 expert iteration)" in (out / "report.md").read_text()
    assert "## Per-decision selection" in (out / "report.md").read_text()


def test_main_job__results_and_report_name_the_package_version(job) -> None:
    import json

    from assemblyzoo import __version__

    args, _ = job
    out = Path(args.out)
    assert json.loads((out / "results.json").read_text())["assemblyzoo"]["version"] == __version__
    assert f"Made by assemblyzoo {__version__}" in (out / "report.md").read_text()


def test_main_job__frontier_of_rungs_s_and_m_with_figures(job) -> None:
    """The frontier stage (issue 22): rungs S and M, every method, a Pareto set, no method
    above a proven optimum (the bench checks it), the figures and the report section."""
    args, result = job
    rungs = result["frontier"]["rungs"]
    assert list(rungs) == ["S", "M"]
    for rung, n_robots in (("S", 4), ("M", 8)):
        block = rungs[rung][args.profile]
        assert block["robots"] == n_robots and block["cases"] == args.frontier_cases
        assert block["pareto"] and set(block["pareto"]) <= set(block["methods"])
        assert "per_case" not in block
        assert (Path(args.out) / "figures" / f"frontier_{rung}.png").read_bytes()[:4] == \
            b"\x89PNG"
        # the per-decision stage's policy (trained on rung S) on every rung, issue 23
        learned = block["methods"][f"policy:per-decision-{args.profile}"]
        assert 0 < learned["efficiency_mean"] <= 1 and learned["ms_per_case_median"] > 0
    policy = Path(args.out) / result["per_decision"]["profiles"][args.profile]["policy_file"]
    assert json.loads(policy.read_text())["training"]["rung"] == "S"
    assert any("trained on size rung S, the env is rung M" in w
               for w in result["frontier"]["meta"]["warnings"])
    assert "Size ladder: every method on one frontier" in (Path(args.out) / "report.md"
                                                            ).read_text()
