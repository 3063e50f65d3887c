"""The CSP of seed A §III as plain data: finite domains, unary masks, bitset tables, transfers.

Variables are ``0..n-1`` (one per grasp of an input assembly of an operation, seed A §III);
values are ``0..d_i-1`` (robot configurations). Constraints:

- unary masks (a value collides with the static scene, seed A §III "values");
- binary compatibility tables between pairs of variables (collision constraints c(x, x'));
  stored as bitsets: row ``a`` of the table of edge (i, j) is ``W(d_j)`` little-endian numpy
  uint64 words, bit ``b`` set when (x_i = a, x_j = b) is allowed;
- transfer constraints t(x, x') (seed A §III): x and x' grasp the same part at the same pose,
  i.e. equal grasp ``labels``. A :class:`Transfer` is one potential regrasp between sequential
  operations; its ``alternatives`` are the transfer constraints that each remove it (seed A
  §III: "solving for any one of these transfer constraints is sufficient").

A :data:`TransferChoice` ``(transfer index, alternative index)`` names one transfer constraint.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: a complete plan: the value index of every variable (a list or an int64 array)
Assignment = Sequence[int] | NDArray[np.int64]

TransferChoice = tuple[int, int]  # (index into CSP.transfers, index into its alternatives)


def n_words(d: int) -> int:
    """uint64 words of a bitset over ``d`` values."""
    return (d + 63) // 64


def pack_rows(allowed: NDArray[np.bool_]) -> NDArray[np.uint64]:
    """(r, d) booleans -> (r, W(d)) little-endian uint64 bitset rows."""
    allowed = np.asarray(allowed, dtype=bool)
    r, d = allowed.shape
    packed = np.packbits(allowed, axis=1, bitorder="little")
    out = np.zeros((r, 8 * n_words(d)), dtype=np.uint8)
    out[:, : packed.shape[1]] = packed
    return out.view("<u8").astype(np.uint64)


def unpack_rows(words: NDArray[np.uint64], d: int) -> NDArray[np.bool_]:
    """Inverse of :func:`pack_rows`: (r, W) words -> (r, d) booleans."""
    as_bytes = np.ascontiguousarray(words, dtype="<u8").view(np.uint8)
    return np.unpackbits(as_bytes, axis=1, bitorder="little")[:, :d].astype(bool)


def row_int(words: NDArray[np.uint64]) -> int:
    """One bitset row as a Python int (bit b = value b), for word-parallel AND in the solvers."""
    return int.from_bytes(np.ascontiguousarray(words, dtype="<u8").tobytes(), "little")


def rows_int(words: NDArray[np.uint64]) -> list[int]:
    """Every row of (r, W) bitset words as Python ints (one bytes copy for all rows)."""
    w = np.ascontiguousarray(words, dtype="<u8")
    raw, n = w.tobytes(), 8 * w.shape[1]
    return [int.from_bytes(raw[k * n:(k + 1) * n], "little") for k in range(w.shape[0])]


@dataclass(frozen=True, slots=True)
class Transfer:
    """A potential regrasp between sequential operations o -> o' (seed A §II-A, §III).

    ``alternatives[k] = (x, x')``: the transfer constraint t(x, x'), satisfied when the values
    of x and x' carry equal grasp labels. Any one satisfied alternative removes the regrasp.
    """

    name: str
    alternatives: tuple[tuple[int, int], ...]


@dataclass(frozen=True, slots=True)
class CSP:
    """A finite binary CSP with grasp labels and potential transfers (seed A §III)."""

    domain_sizes: tuple[int, ...]
    unary: tuple[NDArray[np.bool_], ...]  # per variable (d_i,)
    edges: tuple[tuple[int, int], ...]  # sorted (i, j), i < j, unique
    tables: tuple[NDArray[np.uint64], ...]  # per edge (d_i, W(d_j))
    labels: tuple[NDArray[np.int64], ...]  # per variable (d_i,) grasp label of each value
    groups: tuple[int, ...]  # operation index of each variable
    transfers: tuple[Transfer, ...] = ()
    names: tuple[str, ...] = field(default=())

    @property
    def n_vars(self) -> int:
        return len(self.domain_sizes)

    def allowed(self, i: int, j: int) -> NDArray[np.bool_]:
        """(d_i, d_j) booleans of the constraint between i and j (all True without one)."""
        a, b = (i, j) if i < j else (j, i)
        try:
            k = self.edges.index((a, b))
        except ValueError:
            return np.ones((self.domain_sizes[i], self.domain_sizes[j]), dtype=bool)
        table = unpack_rows(self.tables[k], self.domain_sizes[b])
        return table if i < j else table.T

    def group_variables(self, g: int) -> tuple[int, ...]:
        return tuple(v for v, gv in enumerate(self.groups) if gv == g)

    def choices(self) -> tuple[TransferChoice, ...]:
        """Every transfer constraint, in transfer then alternative order."""
        return tuple((e, k) for e, t in enumerate(self.transfers)
                     for k in range(len(t.alternatives)))


def make_csp(domain_sizes: Sequence[int], constraints: Sequence[tuple[int, int, NDArray]],
             unary: Sequence[NDArray[np.bool_]] | None = None,
             labels: Sequence[NDArray[np.int64]] | None = None,
             groups: Sequence[int] | None = None, transfers: Sequence[Transfer] = (),
             names: Sequence[str] = ()) -> CSP:
    """Build a :class:`CSP` from boolean tables ``(i, j, allowed (d_i, d_j))``.

    Tables on the same pair are intersected; defaults: all values allowed, label = value
    index, every variable in group 0.
    """
    sizes = tuple(int(d) for d in domain_sizes)
    if any(d < 1 for d in sizes):
        raise ValueError(f"every domain needs at least one value, got sizes {sizes}")
    merged: dict[tuple[int, int], NDArray[np.bool_]] = {}
    for i, j, table in constraints:
        i, j = int(i), int(j)
        if i == j or not (0 <= i < len(sizes) and 0 <= j < len(sizes)):
            raise ValueError(f"constraint between {i} and {j}: need two distinct variables")
        t = np.asarray(table, dtype=bool)
        if i > j:
            i, j, t = j, i, t.T
        if t.shape != (sizes[i], sizes[j]):
            raise ValueError(f"table of ({i}, {j}) has shape {t.shape}, "
                             f"expected {(sizes[i], sizes[j])}")
        merged[(i, j)] = merged[(i, j)] & t if (i, j) in merged else t.copy()
    edges = tuple(sorted(merged))
    un = tuple(np.ones(d, dtype=bool) if unary is None else np.asarray(unary[v], dtype=bool)
               for v, d in enumerate(sizes))
    lab = tuple(np.arange(d, dtype=np.int64) if labels is None
                else np.asarray(labels[v], dtype=np.int64) for v, d in enumerate(sizes))
    for v, d in enumerate(sizes):
        if un[v].shape != (d,) or lab[v].shape != (d,):
            raise ValueError(f"unary mask / labels of variable {v} must have shape ({d},)")
    grp = tuple(0 for _ in sizes) if groups is None else tuple(int(g) for g in groups)
    return CSP(sizes, un, edges, tuple(pack_rows(merged[e]) for e in edges), lab, grp,
               tuple(transfers), tuple(names))


def transfer_table(csp: CSP, x: int, y: int) -> NDArray[np.bool_]:
    """(d_x, d_y) booleans of t(x, y): equal grasp labels (seed A §III)."""
    return csp.labels[x][:, None] == csp.labels[y][None, :]


def impose(csp: CSP, choices: Sequence[TransferChoice]) -> CSP:
    """The CSP with the transfer constraints ``choices`` added as binary tables."""
    extra = []
    for e, k in choices:
        x, y = csp.transfers[e].alternatives[k]
        extra.append((x, y, transfer_table(csp, x, y)))
    existing = [(i, j, unpack_rows(t, csp.domain_sizes[j]))
                for (i, j), t in zip(csp.edges, csp.tables, strict=True)]
    return make_csp(csp.domain_sizes, existing + extra, csp.unary, csp.labels, csp.groups,
                    csp.transfers, csp.names)


def violated_constraints(csp: CSP, assignment: Sequence[int],
                         imposed: Sequence[TransferChoice] = ()) -> list[str]:
    """Human-readable list of every unary, binary and imposed-transfer violation."""
    a = [int(v) for v in assignment]
    out = []
    if len(a) != csp.n_vars:
        return [f"assignment has {len(a)} values for {csp.n_vars} variables"]
    for v, val in enumerate(a):
        if not 0 <= val < csp.domain_sizes[v] or not csp.unary[v][val]:
            out.append(f"variable {v} = {val}: not in its domain")
    if out:
        return out
    for (i, j), t in zip(csp.edges, csp.tables, strict=True):
        if not (int(t[a[i], a[j] >> 6]) >> (a[j] & 63)) & 1:
            out.append(f"constraint ({i}, {j}) violated by ({a[i]}, {a[j]})")
    for e, k in imposed:
        x, y = csp.transfers[e].alternatives[k]
        if csp.labels[x][a[x]] != csp.labels[y][a[y]]:
            out.append(f"transfer {csp.transfers[e].name} alternative {k} not satisfied")
    return out


def satisfied_transfers(csp: CSP, assignment: Assignment) -> tuple[TransferChoice, ...]:
    """For each satisfied transfer, its first satisfied alternative (a kept transfer)."""
    out = []
    for e, t in enumerate(csp.transfers):
        for k, (x, y) in enumerate(t.alternatives):
            if csp.labels[x][int(assignment[x])] == csp.labels[y][int(assignment[y])]:
                out.append((e, k))
                break
    return tuple(out)


def regrasp_count(csp: CSP, assignment: Assignment) -> int:
    """Potential regrasps the plan does not remove (seed A §IV: the cost to minimise)."""
    return len(csp.transfers) - len(satisfied_transfers(csp, assignment))


@dataclass(slots=True)
class SearchStats:
    """Work counters of a CSP search (docs/architecture.md#work-counts-and-budgets).

    ``assignments``: values tried by backtracking; ``checks``: constraint (row) checks;
    ``backtracks``: undone assignments; ``steps``: min-conflicts repairs; ``calls``: local
    searches started.
    """

    assignments: int = 0
    checks: int = 0
    backtracks: int = 0
    steps: int = 0
    calls: int = 0

    @property
    def work(self) -> int:
        """The budgeted unit: assignments plus min-conflicts steps."""
        return self.assignments + self.steps

    def add(self, other: SearchStats) -> None:
        self.assignments += other.assignments
        self.checks += other.checks
        self.backtracks += other.backtracks
        self.steps += other.steps
        self.calls += other.calls

    def as_dict(self) -> dict[str, int]:
        return {"assignments": self.assignments, "checks": self.checks,
                "backtracks": self.backtracks, "steps": self.steps, "calls": self.calls,
                "work": self.work}

    def copy(self) -> SearchStats:
        return SearchStats(self.assignments, self.checks, self.backtracks, self.steps,
                           self.calls)


@dataclass(frozen=True, slots=True)
class SearchResult:
    """A solver's outcome: ``status`` is "solved", "unsat" (proven) or "budget" (gave up)."""

    status: str
    assignment: NDArray[np.int64] | None  # (n_vars,) when solved
    stats: SearchStats

    @property
    def solved(self) -> bool:
        return self.status == "solved"


class BitIndex:
    """Python-int bitset rows of a CSP in both directions, and its neighbour lists.

    Built once per CSP by the solvers (arbitrary-precision ints AND word-parallel in C).
    ``rows[(i, j)][a]`` is the set of values of j allowed with x_i = a. Transfer constraints
    are added without rebuilding by :meth:`with_transfers`.
    """

    def __init__(self, csp: CSP) -> None:
        self.csp = csp
        self.unary = [row_int(pack_rows(m[None, :])[0]) for m in csp.unary]
        self.rows: dict[tuple[int, int], list[int]] = {}
        nbrs: list[list[int]] = [[] for _ in range(csp.n_vars)]
        for (i, j), t in zip(csp.edges, csp.tables, strict=True):
            self.rows[(i, j)] = rows_int(t)
            self.rows[(j, i)] = rows_int(pack_rows(unpack_rows(t, csp.domain_sizes[j]).T))
            nbrs[i].append(j)
            nbrs[j].append(i)
        self.neighbours = tuple(tuple(sorted(n)) for n in nbrs)
        self.links: tuple[tuple[int, int], ...] = ()  # imposed transfer constraints (x, x')
        self._label_bits: list[dict[int, int]] | None = None
        self._memo: dict[str, Any] = {}  # per-CSP derived data, shared with the copies

    def memo(self, key: str, build: Callable[[CSP], Any]) -> Any:
        """``build(csp)``, computed once per CSP and shared with :meth:`with_transfers` copies."""
        if key not in self._memo:
            self._memo[key] = build(self.csp)
        return self._memo[key]

    @property
    def label_bits(self) -> list[dict[int, int]]:
        """Per variable: grasp label -> bitset of the values carrying it (built on first use)."""
        if self._label_bits is None:
            out = []
            for lab in self.csp.labels:
                bits: dict[int, int] = {}
                for a, g in enumerate(lab.tolist()):
                    bits[g] = bits.get(g, 0) | (1 << a)
                out.append(bits)
            self._label_bits = out
        return self._label_bits

    def _transfer_rows(self, a: int, b: int) -> list[int]:
        """Rows of t(a, b): for each value of a, the values of b with its grasp label."""
        cache = self._memo.setdefault("transfer_rows", {})
        if (a, b) not in cache:
            bits = self.label_bits[b]
            cache[(a, b)] = [bits.get(g, 0) for g in self.csp.labels[a].tolist()]
        return cache[(a, b)]

    def with_transfers(self, choices: Sequence[TransferChoice]) -> BitIndex:
        """A copy with the transfer constraints ``choices`` as extra rows (AND on shared pairs)."""
        new = object.__new__(BitIndex)
        new.csp, new.unary, new._label_bits = self.csp, self.unary, self.label_bits
        new._memo = self._memo
        new.rows = dict(self.rows)
        nbrs = [set(n) for n in self.neighbours]
        links = list(self.links)
        for e, k in choices:
            x, y = self.csp.transfers[e].alternatives[k]
            links.append((x, y))
            for a, b in ((x, y), (y, x)):
                rows = self._transfer_rows(a, b)
                if (a, b) in new.rows:
                    rows = [r & s for r, s in zip(new.rows[(a, b)], rows, strict=True)]
                new.rows[(a, b)] = rows
            nbrs[x].add(y)
            nbrs[y].add(x)
        new.neighbours = tuple(tuple(sorted(n)) for n in nbrs)
        new.links = tuple(links)
        return new
