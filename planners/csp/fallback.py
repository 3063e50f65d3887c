"""The fallback combinations of seed A Alg. 1 (§IV-B), used once no prioritised one succeeds.

DECISION where seed A is silent (see planners/csp/anytime.py): Alg. 1's loop over the
n-combinations tries the prioritised ones (the kept set S plus one more transfer constraint)
first; the others come in phases j = 1, 2, ...: those that drop j of S's constraints, the
closest to the current plan first, so that every n-combination is tried before Alg. 1 gives up.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence

from assemblyzoo.planners.csp.model import CSP, TransferChoice

__all__ = ["fallback_combinations"]


def fallback_combinations(csp: CSP, kept: Sequence[TransferChoice], order: Sequence[int],
                          j: int) -> Iterator[tuple[TransferChoice, ...]]:
    """The (|kept| + 1)-combinations on distinct transfers that drop exactly j kept ones, lazily.

    j = 0 are the prioritised combinations (kept + one); j = 1, ..., |kept| partition every
    other (|kept| + 1)-combination by how many constraints it shares with ``kept`` (module
    DECISION). A dropped transfer can come back only through another alternative, so at most
    (transfers not kept - 1) single-alternative constraints are dropped.
    """
    rank = {e: i for i, e in enumerate(order)}
    ranked = sorted(kept, key=lambda c: rank[c[0]])
    single = [c for c in ranked if len(csp.transfers[c[0]].alternatives) == 1]
    multi = [c for c in ranked if len(csp.transfers[c[0]].alternatives) > 1]
    spare = len(csp.transfers) - len(ranked) - 1
    for j_multi in range(min(j, len(multi)) + 1):
        if j - j_multi > spare:
            continue
        for drop_single in itertools.combinations(single, j - j_multi):
            for drop_multi in itertools.combinations(multi, j_multi):
                drop = set(drop_single) | set(drop_multi)
                stay = [c for c in ranked if c not in drop]
                used = {e for e, _ in stay} | {e for e, _ in drop_single}
                others = [e for e in order if e not in used]
                for subset in itertools.combinations(others, j + 1):
                    alts = [range(len(csp.transfers[e].alternatives)) for e in subset]
                    for ks in itertools.product(*alts):
                        add = list(zip(subset, ks, strict=True))
                        if not drop.intersection(add):
                            yield tuple(sorted((*stay, *add)))
