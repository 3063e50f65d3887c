"""Names of the readings of seed B §3.3 that the two-stage scheduler offers, by parameter.

Light (no NumPy kernels), so that the CLI can offer them as choices without importing the
planners (tests/test_cli_light.py). What each reading means, and which is the default and why,
is where it is implemented: ``MARGIN_TESTS`` and ``CLEARANCES`` in
planners/scheduling/market.py (§3.3.2-3.3.3), ``RELEGATIONS`` in envs/wing/two_stage.py and
``BAND_SPLITS`` in envs/wing/middle_spar.py (§3.3.1, Fig. 3.8).
"""

from __future__ import annotations

__all__ = ["BAND_SPLITS", "CLEARANCES", "MARGIN_TESTS", "RELEGATIONS", "check_market_readings"]

#: Alg. 1 lines 13-14: the buyer's margin after the sale, or the whole schedule's largest
MARGIN_TESTS: tuple[str, ...] = ("buyer", "schedule")
#: the least w* of a sale: alpha d_ee (Alg. 1 line 22) or d_ee (§3.3.3)
CLEARANCES: tuple[str, ...] = ("alpha-d-ee", "d-ee")
#: where the re-balancing work is relegated from: §3.3.1's chordwise band around the middle
#: spar (Fig. 3.8), or a spanwise band on the pair boundary
RELEGATIONS: tuple[str, ...] = ("middle-spar", "spanwise-band")
#: how the middle spar's band goes to the robots (§3.3.1 condition (iii), and two others)
BAND_SPLITS: tuple[str, ...] = ("equal-time", "pairs", "balanced")


def check_market_readings(margin_test: str, clearance: str) -> None:
    """``ValueError`` unless ``margin_test`` is one of ``MARGIN_TESTS`` and ``clearance`` one
    of ``CLEARANCES`` (the market's and the nominal plan's parameters of the same names)."""
    if margin_test not in MARGIN_TESTS:
        raise ValueError(f"margin_test must be one of {MARGIN_TESTS}, got {margin_test!r}")
    if clearance not in CLEARANCES:
        raise ValueError(f"clearance must be one of {CLEARANCES}, got {clearance!r}")
