"""Seeding: every result is reproducible from one seed, and every derived stream comes from
here (docs/architecture.md#seeding: one ``np.random.Generator`` passed in, no global RNG, no hash
order).

Derived streams are NumPy ``SeedSequence`` children or keyed sequences, so they are the same
in any process and independent of the order in which they are drawn:

* :func:`child_sequences` — ``n`` independent streams of one seed (one per operation, per COA,
  per profile × COA cell);
* :func:`keyed_sequence` — the stream of one item named by integer keys (a size of the scale
  sweep), independent of which other items exist;
* :func:`derived_seed` — an integer seed for one item (a dataset's case ``c``: the
  failure-instance seed of ``case_seed``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["child_sequences", "derived_seed", "keyed_sequence", "make_rng", "spawn"]


def make_rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    """Return a PCG64 generator for ``seed`` (a generator passes through unchanged)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        raise ValueError("a seed is required: pass an int or an np.random.Generator")
    return np.random.default_rng(int(seed))


def spawn(rng: np.random.Generator, n: int) -> list[np.random.Generator]:
    """``n`` independent child generators of ``rng`` (stable across processes)."""
    return [np.random.Generator(bg) for bg in rng.bit_generator.spawn(n)]


def child_sequences(seed: int, n: int) -> list[np.random.SeedSequence]:
    """``n`` independent streams of ``seed`` (``np.random.default_rng`` takes each)."""
    return np.random.SeedSequence(seed).spawn(n)


def keyed_sequence(*keys: int) -> np.random.SeedSequence:
    """The stream named by the integer ``keys`` (the same whatever else is drawn)."""
    return np.random.SeedSequence([int(k) for k in keys])


def derived_seed(keys: Sequence[int]) -> int:
    """A 32-bit integer seed named by the integer ``keys``."""
    return int(keyed_sequence(*keys).generate_state(1)[0])
