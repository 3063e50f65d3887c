"""``bench mobility`` (seed B §4.5): both mobility readings reported next to each other."""

from __future__ import annotations

import numpy as np
import pytest

from assemblyzoo.training.experiments import mobility_bench as mb


@pytest.fixture(scope="module")
def small() -> dict:
    return mb.run_benchmark(mb.MobilityBenchArgs(profiles=("ch4-5",), cases=14, seed=3,
                                                 coas=(1,), increments=1, events=2))


def test_mobility_bench__reports_the_preplaced_reading_next_to_the_nominal_one(small) -> None:
    r = small["per_profile"]["ch4-5"]
    for key in ("baseline", "placement", "citysplit", "citysplit_all",
                "cases_gaining_from_mobility", "mobility_gain_on_gaining_cases",
                "gaining_cases", "recovered_value_usd", "rail_pays_for_itself",
                "bottom_efficiencies", "citysplit_mobile_preplaced"):
        assert key in r
    e = {m: np.array(v) for m, v in r["bottom_efficiencies"].items()}
    assert set(e) == set(mb.METHODS) and len(e["baseline"]) == r["bottom_cases"] == 2
    for suffix, method in mb.READINGS.items():
        gain = e[method] - e["citysplit"]
        assert r["cases_gaining_from_mobility" + suffix] == int((gain > 1e-12).sum())
        assert r["mobility_gain_over_citysplit" + suffix] == pytest.approx(gain.mean())
        assert "recovered_value_usd" + suffix in r and "break_even_months" + suffix in r
    assert r["citysplit_gain_over_baseline"] == pytest.approx(
        (e["citysplit"] - e["baseline"]).mean())
    assert r["schedules_with_separation_violations"] == 0
    for reading in ("nominal", "preplaced"):
        d = r["first_event_decomposition"][reading]
        assert sum(d["work_share"].values()) == pytest.approx(1.0)
        assert sum(d["relation"].values()) == d["events"]
    assert "cs_mob_preplac" in mb.format_table(small)


def test_mobility_bench__is_deterministic_for_a_seed(small) -> None:
    again = mb.run_benchmark(mb.MobilityBenchArgs(profiles=("ch4-5",), cases=14, seed=3,
                                                  coas=(1,), increments=1, events=2))
    a, b = small["per_profile"]["ch4-5"], again["per_profile"]["ch4-5"]
    assert a["bottom_efficiencies"] == b["bottom_efficiencies"]
    assert a["first_event_decomposition"] == b["first_event_decomposition"]
