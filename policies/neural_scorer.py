"""A neural candidate scorer: the second per-decision learner beside extra-trees.

``PerDecisionPolicy`` (``policies/per_decision.py``) scores each outcome of a SPIA decision
alone with a forest trained on absolute regrets. ``NeuralPerDecisionPolicy`` plays the same
way (``OutcomeChooser``: the outcome of least score, ties to the base heuristic's) but scores a
decision's candidates together and in size-agnostic units (``neural_features.size_agnostic``),
so that one policy can read every cell of the size ladder (4 to 40 robots):

- ``CandidateScorer`` (torch): a shared per-candidate MLP encoder (m -> hidden -> hidden,
  ReLU), one multi-head self-attention block across the decision's candidates (padded ones
  masked), residual + LayerNorm, and a linear head: one score per candidate, lower is better;
- training is cost-sensitive and listwise: within each decision the target is
  softmax(-regret / temperature) and the prediction softmax(-score); the loss is their
  cross-entropy averaged over decisions (decisions of one candidate carry no signal and are
  skipped), with Adam over shuffled, padded batches of decisions. The seed fixes the weights'
  initialisation (``torch.manual_seed`` under ``fork_rng``) and the shuffle
  (``np.random.default_rng``); torch runs on ``threads`` threads, restored afterwards, so one
  seed and one data set give bit-identical weights in any process;
- inference replays the module in numpy (``neural_features.forward``; its argmin is the
  torch forward's, tests compare them). ``time.perf_counter`` over 300 decisions of k = 2..10
  real candidate rows, hidden 64, 4 heads, one thread, median of 7 runs on a shared 2-core
  machine: the forward pass alone 99 us per decision in numpy, 206 us in torch under
  ``inference_mode``; the whole ``predict`` (with ``size_agnostic``) 147 us, against 379 us
  for ``predict_torch``. So ``predict`` uses numpy; ``predict_torch`` stays for the tests.

Files: the per-decision policy document (``FORMAT``, version 2, with ``training`` and
``assemblyzoo``) plus ``learner: "neural"``, ``architecture`` (every hyper-parameter, the
model feature names, the normalisation version) and ``weights`` (name -> shape, dtype
float32, base64 of the little-endian bytes), docs/formats.md#per-decision-policy.
``per_decision_files.policy_from_dict`` reads either learner's file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from assemblyzoo.planners.scheduling.heuristics import N_HEURISTICS
from assemblyzoo.planners.scheduling.spia_decisions import FEATURES, MODEL_FEATURES
from assemblyzoo.policies.neural_features import (
    NORMALISATION,
    decode_array,
    encode_array,
    forward,
    numpy_weights,
    size_agnostic,
    weight_shapes,
)
from assemblyzoo.policies.origin import PolicyOrigin
from assemblyzoo.policies.per_decision import FORMAT, ORIGIN_KEYS, VERSION, OutcomeChooser
from assemblyzoo.policies.policy_checks import check_features_and_ids, is_int

LEARNER = "neural"
#: scores within this of a decision's best count as ties (the first row, the base, wins)
TIE = 1e-6
#: the keys of a neural policy file, in the order ``to_dict`` writes them
KEYS = ("format", "version", "learner", "features", "base", "candidates", "architecture",
        "n_rows", "weights", *ORIGIN_KEYS)
#: the training hyper-parameters of ``architecture`` and their types (ints, then floats)
_INT_PARAMS = ("hidden", "heads", "epochs", "batch_decisions", "random_state", "threads")
_FLOAT_PARAMS = ("lr", "temperature")


class CandidateScorer(nn.Module):
    """Scores (B, k) of B padded decisions' candidate rows (B, k, m) (module docstring);
    ``shift``/``scale`` standardise the inputs (fitted on the training rows)."""

    shift: torch.Tensor
    scale: torch.Tensor

    def __init__(self, n_inputs: int, hidden: int = 64, heads: int = 4) -> None:
        super().__init__()
        self.register_buffer("shift", torch.zeros(n_inputs))
        self.register_buffer("scale", torch.ones(n_inputs))
        self.encoder = nn.Sequential(nn.Linear(n_inputs, hidden), nn.ReLU(),
                                     nn.Linear(hidden, hidden), nn.ReLU())
        self.attention = nn.MultiheadAttention(hidden, heads, batch_first=True)
        self.norm = nn.LayerNorm(hidden)
        self.head = nn.Linear(hidden, 1)

    def forward(self, x: torch.Tensor, pad: torch.Tensor | None = None) -> torch.Tensor:
        h = self.encoder((x - self.shift) / self.scale)
        a, _ = self.attention(h, h, h, key_padding_mask=pad, need_weights=False)
        return self.head(self.norm(h + a)).squeeze(-1)


@contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """torch on ``n`` intra-op threads inside the block, the caller's count restored after."""
    old = torch.get_num_threads()
    torch.set_num_threads(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(old)


def listwise_loss(scores: torch.Tensor, regret: torch.Tensor, pad: torch.Tensor,
                  temperature: float) -> torch.Tensor:
    """Mean over decisions of the cross-entropy of softmax(-regret / T) to softmax(-score),
    padded candidates (``pad`` True) excluded from both."""
    neg = float("-inf")
    log_q = torch.log_softmax((-scores).masked_fill(pad, neg), dim=1).masked_fill(pad, 0.0)
    target = torch.softmax((-regret / temperature).masked_fill(pad, neg), dim=1)
    return -(target * log_q).sum(dim=1).mean()


class NeuralPerDecisionPolicy(OutcomeChooser):
    """The neural scorer as a per-decision policy (module docstring).

    Parameters: ``base`` and ``candidates`` (as ``PerDecisionPolicy``), ``hidden``, ``heads``,
    ``epochs``, ``lr`` (Adam), ``batch_decisions`` (decisions per step), ``temperature`` (h,
    of the target's softmax), ``random_state``, ``threads`` (torch's, during ``fit`` and
    ``predict_torch``). Fitted: ``weights_`` (name -> float32 array), ``n_rows_``."""

    origin: PolicyOrigin | None = None

    def __init__(self, base: int = 5, candidates: Sequence[int] = tuple(range(N_HEURISTICS)),
                 hidden: int = 64, heads: int = 4, epochs: int = 40, lr: float = 3e-3,
                 batch_decisions: int = 32, temperature: float = 0.02, random_state: int = 0,
                 threads: int = 1) -> None:
        if hidden < 1 or heads < 1 or hidden % heads:
            raise ValueError(f"hidden ({hidden}) must be a positive multiple of heads ({heads})")
        self.base = base
        self.candidates = tuple(int(k) for k in candidates)
        self.hidden, self.heads, self.epochs = int(hidden), int(heads), int(epochs)
        self.lr, self.batch_decisions = float(lr), int(batch_decisions)
        self.temperature, self.random_state = float(temperature), int(random_state)
        self.threads = int(threads)

    # -- training ---------------------------------------------------------------------------
    def fit(self, x: NDArray[np.float64], y: NDArray[np.float64],
            group: NDArray[np.int64] | None = None) -> NeuralPerDecisionPolicy:
        """Train on rows ``x`` (raw ``MODEL_FEATURES``), regrets ``y`` (h) and each row's
        decision ``group`` (required: the loss compares a decision's candidates)."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != len(MODEL_FEATURES) or len(y) != len(x):
            raise ValueError(f"expected ({len(y)}, {len(MODEL_FEATURES)}) features, got "
                             f"{x.shape}")
        if group is None or len(group) != len(x):
            raise ValueError("the neural learner needs each row's decision (group, one per row)")
        z, regret, starts, sizes = _decisions(x, y, np.asarray(group))
        with torch_threads(self.threads), torch.random.fork_rng(devices=[]):
            torch.manual_seed(self.random_state)
            model = CandidateScorer(len(MODEL_FEATURES), self.hidden, self.heads)
            if len(z):
                _standardise(model, z)
                self._train(model, torch.from_numpy(z), torch.from_numpy(regret), starts, sizes)
        self.weights_ = {k: v.detach().numpy().astype(np.float32).copy()
                         for k, v in model.state_dict().items()}
        self.n_rows_ = int(len(x))
        self._numpy: Any = None
        return self

    def _train(self, model: CandidateScorer, z: torch.Tensor, regret: torch.Tensor,
               starts: NDArray[np.int64], sizes: NDArray[np.int64]) -> None:
        opt = torch.optim.Adam(model.parameters(), lr=self.lr)
        rng = np.random.default_rng(self.random_state)
        model.train()
        for _ in range(self.epochs):
            order = rng.permutation(len(starts))
            for b in range(0, len(order), self.batch_decisions):
                pos, pad = _batch(starts, sizes, order[b:b + self.batch_decisions])
                loss = listwise_loss(model(z[pos], pad), regret[pos], pad, self.temperature)
                opt.zero_grad()
                loss.backward()
                opt.step()

    # -- inference --------------------------------------------------------------------------
    def predict(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """(k,) scores of ONE decision's k rows (lower is better; ``choose`` plays the
        argmin), by the numpy forward pass; scores within ``TIE`` of the best equal it, so the
        first such row (the base heuristic's outcome) wins a near tie."""
        w = self._numpy_weights()
        return _snap(forward(w, size_agnostic(x), self.heads))

    def predict_torch(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """``predict`` by the torch module (one batched pass under ``inference_mode``)."""
        model = self.module()
        with torch_threads(self.threads), torch.inference_mode():
            z = torch.from_numpy(size_agnostic(x).astype(np.float32))[None]
            return _snap(model(z)[0].numpy().astype(np.float64))

    def module(self) -> CandidateScorer:
        """The fitted weights as a torch ``CandidateScorer`` in eval mode (built once)."""
        self._check_fitted()
        cached = getattr(self, "_module", None)
        if cached is None or cached[0] is not self.weights_:
            with torch.random.fork_rng(devices=[]):
                model = CandidateScorer(len(MODEL_FEATURES), self.hidden, self.heads)
            model.load_state_dict({k: torch.from_numpy(v.copy())
                                   for k, v in self.weights_.items()})
            cached = self._module = (self.weights_, model.eval())
        return cached[1]

    def _numpy_weights(self) -> dict[str, NDArray[np.float64]]:
        self._check_fitted()
        cached = getattr(self, "_numpy", None)
        if cached is None or cached[0] is not self.weights_:
            cached = self._numpy = (self.weights_, numpy_weights(self.weights_))
        return cached[1]

    def _check_fitted(self) -> None:
        if not hasattr(self, "weights_"):
            raise RuntimeError("fit the policy first")

    # -- files ------------------------------------------------------------------------------
    def architecture(self) -> dict[str, Any]:
        """The file's ``architecture``: every hyper-parameter, the inputs, the normalisation."""
        return {"model_features": list(MODEL_FEATURES), "normalisation": NORMALISATION,
                "hidden": self.hidden, "heads": self.heads, "epochs": self.epochs,
                "lr": self.lr, "batch_decisions": self.batch_decisions,
                "temperature": self.temperature, "random_state": self.random_state,
                "threads": self.threads}

    def to_dict(self) -> dict[str, Any]:
        """The file's document (``KEYS``; docs/formats.md#per-decision-policy)."""
        from assemblyzoo.provenance import provenance

        if not hasattr(self, "weights_"):
            raise RuntimeError("fit the policy before saving it")
        origin = self.origin
        return {"format": FORMAT, "version": VERSION, "learner": LEARNER,
                "features": list(FEATURES), "base": self.base,
                "candidates": list(self.candidates), "architecture": self.architecture(),
                "n_rows": self.n_rows_,
                "weights": {k: encode_array(v) for k, v in self.weights_.items()},
                "training": None if origin is None else origin.training_dict(),
                "assemblyzoo": (origin.package if origin is not None and origin.package
                                else provenance())}

    @staticmethod
    def model_part(doc: dict[str, Any]) -> dict[str, Any]:
        """``doc`` without its origin keys (as ``PerDecisionPolicy.model_part``)."""
        return {k: v for k, v in doc.items() if k not in ORIGIN_KEYS}

    @staticmethod
    def from_dict(doc: dict[str, Any]) -> NeuralPerDecisionPolicy:
        """A policy from ``to_dict``'s document; every mismatch raises a one-line
        ``ValueError`` naming the key (``weights.head.weight.shape: ...``)."""
        _check_header(doc)
        arch = _check_architecture(doc["architecture"])
        pol = NeuralPerDecisionPolicy(doc["base"], doc["candidates"],
                                      **{k: arch[k] for k in _INT_PARAMS + _FLOAT_PARAMS})
        weights = doc["weights"]
        shapes = weight_shapes(len(MODEL_FEATURES), pol.hidden)
        if not isinstance(weights, dict) or set(weights) != set(shapes):
            raise ValueError(f"weights: an object with exactly {', '.join(shapes)}")
        pol.weights_ = {k: decode_array(weights[k], s, f"weights.{k}")
                        for k, s in shapes.items()}
        pol.n_rows_ = int(doc["n_rows"])
        if doc.get("training") is not None:
            pol.origin = PolicyOrigin.from_training(doc["training"], doc.get("assemblyzoo"))
        return pol

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), allow_nan=False) + "\n")

    @staticmethod
    def load(path: str | Path) -> NeuralPerDecisionPolicy:
        return NeuralPerDecisionPolicy.from_dict(json.loads(Path(path).read_text()))


# -- helpers -----------------------------------------------------------------------------------
def _decisions(x: NDArray[np.float64], y: NDArray[np.float64], group: NDArray[Any]
               ) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.int64],
                          NDArray[np.int64]]:
    """The rows of decisions with two or more candidates, each decision's rows contiguous in
    their order: size-agnostic features, regrets, and each decision's first row and size."""
    z = size_agnostic(x, group)
    _, inv = np.unique(group, return_inverse=True)
    inv = inv.reshape(-1)
    keep = np.bincount(inv)[inv] >= 2
    order = np.flatnonzero(keep)[np.argsort(inv[keep], kind="stable")]
    sizes = np.bincount(inv[order])
    sizes = sizes[sizes > 0].astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return z[order].astype(np.float32), y[order].astype(np.float32), starts, sizes


def _standardise(model: CandidateScorer, z: NDArray[np.float32]) -> None:
    """The input buffers: each column's mean and standard deviation (1 where constant)."""
    std = z.std(axis=0)
    model.shift.copy_(torch.from_numpy(z.mean(axis=0)))
    model.scale.copy_(torch.from_numpy(np.where(std > 1e-6, std, 1.0).astype(np.float32)))


def _batch(starts: NDArray[np.int64], sizes: NDArray[np.int64], idx: NDArray[np.int64]
           ) -> tuple[torch.Tensor, torch.Tensor]:
    """Row indices (B, K) of decisions ``idx`` padded to their largest size K (a padded slot
    repeats the decision's first row) and the padding mask (True: padded)."""
    s, n = starts[idx, None], sizes[idx, None]
    cols = np.arange(int(n.max()))[None, :]
    pad = cols >= n
    return torch.from_numpy(np.where(pad, s, s + cols)), torch.from_numpy(pad)


def _snap(scores: NDArray[np.float64]) -> NDArray[np.float64]:
    best = scores.min()
    return np.where(scores - best <= TIE, best, scores)


def _check_header(doc: Any) -> None:
    """Format, version 2, learner, exactly ``KEYS``, features, heuristic ids, ``n_rows``."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"not a per-decision policy file (format must be {FORMAT!r})")
    if doc.get("version") != VERSION or doc.get("learner") != LEARNER:
        raise ValueError(f"version/learner: a neural policy file is version {VERSION}, "
                         f"learner {LEARNER!r}")
    if set(doc) != set(KEYS):
        extra, missing = sorted(set(doc) - set(KEYS)), sorted(set(KEYS) - set(doc))
        raise ValueError(f"{(extra or missing)[0]}: {'unknown' if extra else 'missing'} key "
                         f"of a neural policy file")
    check_features_and_ids(doc)
    if not is_int(doc["n_rows"]) or doc["n_rows"] < 0:
        raise ValueError("n_rows: an integer >= 0")


def _check_architecture(arch: Any) -> dict[str, Any]:
    """``architecture``: this version's inputs and normalisation, positive integers and
    finite positive floats, ``hidden`` a multiple of ``heads``."""
    keys = ("model_features", "normalisation", *_INT_PARAMS, *_FLOAT_PARAMS)
    if not isinstance(arch, dict) or set(arch) != set(keys):
        raise ValueError(f"architecture: an object with exactly {', '.join(keys)}")
    if arch["model_features"] != list(MODEL_FEATURES):
        raise ValueError("architecture.model_features: differ from this version's")
    if arch["normalisation"] != NORMALISATION:
        raise ValueError(f"architecture.normalisation: {arch['normalisation']!r}, this "
                         f"version reads {NORMALISATION}")
    for k in _INT_PARAMS:
        if not is_int(arch[k]) or arch[k] < (0 if k in ("epochs", "random_state") else 1):
            raise ValueError(f"architecture.{k}: an integer >= 1 (epochs, random_state >= 0)")
    for k in _FLOAT_PARAMS:
        v = arch[k]
        if isinstance(v, bool) or not isinstance(v, int | float) or not (
                math.isfinite(v) and v > 0):
            raise ValueError(f"architecture.{k}: a finite number > 0")
    if arch["hidden"] % arch["heads"]:
        raise ValueError("architecture.heads: must divide hidden")
    return arch
