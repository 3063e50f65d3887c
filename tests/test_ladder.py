"""The size ladder (issue 22 item 1, ``envs/wing/ladder.py``): rung S is the mock wing's
cases byte for byte, every rung's cases repeat across processes, and a rung is named by its
name or its cell spec."""

from __future__ import annotations

import subprocess
import sys

import pytest

from assemblyzoo.envs.wing.ladder import RUNGS, parse_rung, rung_case
from assemblyzoo.envs.wing.large_cell import LargeCellSpec
from assemblyzoo.envs.wing.spia_case import generate_case
from tests.test_spia_start_tools import digest


def test_rung_s__is_the_mock_wing_case_byte_for_byte() -> None:
    for profile, seed in (("ch5-1", 0), ("ch5-2", 9)):
        assert digest(rung_case("S", profile, seed)) == digest(generate_case(profile, seed))


def test_rungs__grow_in_robots_and_tasks() -> None:
    sizes = [(r.robots, len(rung_case(r, "ch5-1", 1).cities))
             for r in (RUNGS["S"], RUNGS["M"], RUNGS["L"])]
    assert [n for n, _ in sizes] == [4, 8, 16]
    assert sizes[0][1] < sizes[1][1] < sizes[2][1]
    for r in (RUNGS["M"], RUNGS["L"]):
        assert rung_case(r, "ch5-1", 1).problem.n_robots == r.robots


@pytest.mark.slow
def test_rung_cases__repeat_in_another_process() -> None:
    here = {r: digest(rung_case(r, "ch5-2", 3)) for r in ("S", "M")}
    code = ("from tests.test_spia_start_tools import digest\n"
            "from assemblyzoo.envs.wing.ladder import rung_case\n"
            "print({r: digest(rung_case(r, 'ch5-2', 3)) for r in ('S', 'M')})\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=300)
    assert out.stdout.strip().splitlines()[-1] == str(here)


@pytest.mark.parametrize(("text", "name"), [("S", "S"), ("m", "M"), ("mock", "S"),
                                            ("pairs=8", "L"), ("pairs=20", "XL"),
                                            ("pairs=3,density=0.5", "pairs=3,density=0.5"),
                                            ("pairs=3,density=1", "pairs=3")])
def test_parse_rung__by_name_or_cell_spec(text: str, name: str) -> None:
    assert parse_rung(text).name == name


def test_parse_rung__a_cell_of_its_own_keeps_its_spec() -> None:
    r = parse_rung("pairs=3,density=0.5")
    assert r.cell == LargeCellSpec(3, 0.5) and r.robots == 6
    assert r.cell_text == "pairs=3,density=0.5"
    assert RUNGS["M"].cell_text == "pairs=4" and RUNGS["S"].cell_text == "mock"


@pytest.mark.parametrize("text", ["XXL", "pairs=0", "pairs=4,width=2", ""])
def test_parse_rung__refuses_what_it_cannot_read(text: str) -> None:
    with pytest.raises(ValueError):
        parse_rung(text)


@pytest.mark.slow
def test_envs_on_rung_m__pass_the_gymnasium_and_pettingzoo_checks() -> None:
    """``WingHeuristic-v0`` and ``wing_auction_v0`` take the rung (one agent per arm) and pass
    their libraries' own checks with default arguments."""
    import gymnasium
    from gymnasium.utils.env_checker import check_env
    from pettingzoo.test import api_test, parallel_api_test

    import assemblyzoo.envs  # noqa: F401  (registers the ids)
    from assemblyzoo.envs import wing_auction_v0

    env = gymnasium.make("assemblyzoo/WingHeuristic-v0", rung="M")
    check_env(env.unwrapped)
    env.reset(seed=3)
    assert env.unwrapped.case.problem.n_robots == 8
    par = wing_auction_v0.parallel_env(rung="M")
    parallel_api_test(par)
    assert len(par.possible_agents) == 8
    api_test(wing_auction_v0.env(rung="M"))


def test_envs__refuse_a_bad_rung_and_a_coa_off_the_mock_wing() -> None:
    from assemblyzoo.envs import wing_auction_v0
    from assemblyzoo.envs.wing.heuristic_env import WingHeuristicEnv

    with pytest.raises(ValueError, match="rung"):
        wing_auction_v0.parallel_env(rung="XXL")
    with pytest.raises(ValueError, match="coa"):
        WingHeuristicEnv(coa=2, rung="M")
