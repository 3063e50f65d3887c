"""The distinct-outcome view of wing_auction_v0, its shaping term, and MaskablePPO as a
per-decision policy (training/per_decision_rl.py)."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.envs.wing.auction_core import OBS_SIZE, AuctionCore
from assemblyzoo.envs.wing.spia_case import efficiency_eq_5_3, generate_case
from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS, Heuristic
from assemblyzoo.planners.scheduling.rollout import _state_key, completion_cost, outcome_classes
from assemblyzoo.planners.scheduling.spia import spia


@pytest.mark.parametrize("seed", range(4))
def test_outcome_classes__every_heuristic_lands_on_its_mapped_outcome(seed):
    """Stepping heuristic k itself gives the state of the outcome ``outcome_classes`` maps it
    to, at every decision of a SBS-played auction."""
    core = AuctionCore.for_case(generate_case("ch5-2" if seed % 2 else "ch5-1", seed))
    cands = [Heuristic.from_id(k) for k in range(N_HEURISTICS)]
    while not core.done:
        a = core.auction
        actor = a.next_bidder()
        outcomes, of = outcome_classes(a, cands)
        assert sorted(of) == list(range(N_HEURISTICS))
        for k in range(N_HEURISTICS):
            nxt = a.copy()
            nxt.step(cands[k])
            assert _state_key(nxt, actor) == _state_key(outcomes[of[k]][0], actor)
        mask = core.action_mask()
        assert mask.sum() == len(outcomes) and all(mask[h] for _, h in outcomes)
        assert core.observation(actor).shape == (OBS_SIZE,)
        core.step(5)


def test_shaping__telescopes_to_the_gain_over_its_base():
    """The shaping terms of an episode add up to weight * (base's makespan - final
    makespan), in hours; playing the base itself earns 0."""
    case = generate_case("ch5-1", 11)
    base_ms = completion_cost(AuctionCore.for_case(case).auction, Heuristic.from_id(5))[0]
    for ids in ([5], [0, 31, 7], [12]):
        core = AuctionCore.for_case(case, shaping=(2.0, 5))
        total, i = 0.0, 0
        while not core.done:
            total += core.step(ids[i % len(ids)])["shaping"]
            i += 1
        final = max(r.makespan for r in core.auction.robots)
        assert total == pytest.approx(2.0 * (base_ms - final) / 3600.0, abs=1e-9)
        if ids == [5]:
            assert total == pytest.approx(0.0, abs=1e-9)


def test_wing_auction__masked_ids_play_their_representative_and_raise_when_asked():
    from assemblyzoo.envs import wing_auction_v0
    from assemblyzoo.errors import InvalidActionError

    env = wing_auction_v0.raw_env(masked_action="raise")
    env.reset(seed=2)
    while not env.terminations[env.agent_selection]:
        mask = env.observe(env.agent_selection)["action_mask"]
        if mask.sum() < N_HEURISTICS:
            with pytest.raises(InvalidActionError, match="is masked"):
                env.step(int(np.flatnonzero(mask == 0)[0]))
            break
        env.step(int(np.flatnonzero(mask)[0]))
    else:
        pytest.fail("no decision with fewer outcomes than heuristics")
    # the default: a constant id, masked or not, is SPIA with that id
    env = wing_auction_v0.raw_env()
    env.reset(seed=2)
    case = env.core.case
    for _agent in env.agent_iter():
        obs, r, term, trunc, _ = env.last()
        env.step(None if term or trunc else 30)
    res = spia(case.problem, 30)
    assert r == pytest.approx(efficiency_eq_5_3(case, res.makespan, res.tool_changes))


def test_maskable_ppo__warm_started_model_saves_and_evaluates_through_the_cli(tmp_path,
                                                                             monkeypatch):
    """A tiny warm-started MaskablePPO: its zip drives wing_auction_v0 through
    ``evaluate --policy PATH.zip`` exactly as ``play`` drives the same case; training leaves
    no SB3 log folder in the temporary directory."""
    pytest.importorskip("sb3_contrib")
    import json
    import tempfile

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))

    from assemblyzoo.cli import main
    from assemblyzoo.envs import wing_auction_v0
    from assemblyzoo.policies.per_decision import PerDecisionPolicy, dagger, spia_process
    from assemblyzoo.training.per_decision_rl import PerDecisionRLArgs, play, train

    seeds = [101, 102]
    cases = [generate_case("ch5-1", s) for s in seeds]
    il, _, _ = dagger(spia_process([c.problem for c in cases]), range(2), PerDecisionPolicy(),
                      1)
    model, cloned, summary = train(PerDecisionRLArgs(steps=256, n_steps=64, bc_epochs=3),
                                   seeds, il, cases)
    assert summary["bc_samples"] > 0 and summary["bc_loss_last"] < summary["bc_loss_first"]
    assert not [p.name for p in scratch.iterdir() if p.name.startswith("SB3-")]
    path = tmp_path / "ppo.zip"
    model.save(path)
    out = tmp_path / "eval.json"
    assert main(["evaluate", "--env", "wing_auction_v0", "--policy", str(path),
                 "--episodes", "1", "--seed", "3", "--json", str(out), "--quiet"]) == 0
    env = wing_auction_v0.env()
    env.reset(seed=3)
    result, choices = play(model, env.unwrapped.core.case)
    want = efficiency_eq_5_3(env.unwrapped.core.case, result.makespan, result.tool_changes)
    assert json.loads(out.read_text())["mean_return"] == pytest.approx(want)
    assert len(choices) > 0
