"""Per-decision policy files of either learner, by the document's ``learner``.

A per-decision policy file (docs/formats.md#per-decision-policy) holds an extra-trees forest
(``policies/per_decision.PerDecisionPolicy``; files without ``learner`` are such, as every file
before the neural learner) or the neural candidate scorer
(``policies/neural_scorer.NeuralPerDecisionPolicy``, ``learner: "neural"``). Both play through
``choose`` / ``play``, so a reader that only plays a policy takes either from here. torch is
imported only for a neural file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from assemblyzoo.policies.per_decision import PerDecisionPolicy

if TYPE_CHECKING:
    from assemblyzoo.policies.neural_scorer import NeuralPerDecisionPolicy

#: the ``learner`` values this version reads; a file without the key is ``extra-trees``
LEARNERS = ("extra-trees", "neural")


def learner_of(doc: Any) -> Any:
    """A document's ``learner`` (``"extra-trees"`` when it has none)."""
    return doc.get("learner", "extra-trees") if isinstance(doc, dict) else "extra-trees"


def policy_from_dict(doc: Any) -> PerDecisionPolicy | NeuralPerDecisionPolicy:
    """The policy of a per-decision policy document, by its learner; an unknown learner or
    an invalid document is a one-line ``ValueError`` naming the key."""
    learner = learner_of(doc)
    if learner == "extra-trees":
        return PerDecisionPolicy.from_dict(doc)
    if learner == "neural":
        from assemblyzoo.policies.neural_scorer import NeuralPerDecisionPolicy

        return NeuralPerDecisionPolicy.from_dict(doc)
    raise ValueError(f"learner: {learner!r} is not one this version reads "
                     f"({', '.join(LEARNERS)})")


def load_per_decision_policy(path: str | Path) -> PerDecisionPolicy | NeuralPerDecisionPolicy:
    """``policy_from_dict`` of a JSON file (``ValueError`` for bad JSON, as for a bad key)."""
    return policy_from_dict(json.loads(Path(path).read_text()))
