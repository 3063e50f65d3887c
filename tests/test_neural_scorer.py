"""The neural per-decision learner (policies/neural_scorer.py, policies/neural_features.py) and
the learner-dispatching loader (policies/per_decision_files.py)."""

import base64
import contextlib
import io
import json
import subprocess
import sys

import numpy as np
import pytest

from assemblyzoo.envs.wing.spia_case import generate_case
from assemblyzoo.planners.scheduling.separation import separation_violations
from assemblyzoo.planners.scheduling.spia_decisions import (
    FEATURES,
    MODEL_FEATURES,
    decision_features,
)
from assemblyzoo.planners.scheduling.timeline import TASK
from assemblyzoo.policies.neural_features import size_agnostic
from assemblyzoo.policies.neural_scorer import NeuralPerDecisionPolicy
from assemblyzoo.policies.per_decision import PerDecisionPolicy, dagger, spia_process
from assemblyzoo.policies.per_decision_files import load_per_decision_policy, policy_from_dict

GAIN = FEATURES.index("actor_makespan_gain_h")
LOAD = FEATURES.index("mean_load_after_h")
HOURS = [i for i, f in enumerate(MODEL_FEATURES) if f.removesuffix("_vs_mean").endswith("_h")]
SMALL = dict(hidden=16, heads=2, epochs=15, batch_decisions=32)


def _decisions(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` synthetic decisions of 2..6 candidates: random features (times > 0, one load
    per decision), regret the candidate's ``actor_makespan_gain_h`` (candidates about 0.2 h
    apart) above the decision's least."""
    rng = np.random.default_rng(seed)
    xs, ys, gs = [], [], []
    for d in range(n):
        raw = rng.uniform(0.05, 2.0, (int(rng.integers(2, 7)), len(FEATURES)))
        raw[:, LOAD] = rng.uniform(0.5, 1.5)  # the decision's time scale
        raw[:, GAIN] = 0.1 + 0.2 * rng.permutation(len(raw)) + rng.uniform(0, 0.05, len(raw))
        xs.append(decision_features(raw))
        ys.append(raw[:, GAIN] - raw[:, GAIN].min())
        gs.append(np.full(len(raw), d))
    return np.vstack(xs), np.concatenate(ys), np.concatenate(gs)


@pytest.fixture(scope="module")
def synthetic():
    x, y, g = _decisions(300, 0)
    return NeuralPerDecisionPolicy(**SMALL).fit(x, y, g)


def test_size_agnostic__scaling_every_time_leaves_it_unchanged_and_groups_are_decisions():
    x, _, g = _decisions(20, 1)
    z = size_agnostic(x, g)
    scaled = x.copy()
    scaled[:, HOURS] *= 3.7
    assert np.allclose(size_agnostic(scaled, g), z)
    # one call over many decisions == one call per decision
    per = np.vstack([size_agnostic(x[g == d]) for d in range(20)])
    assert np.allclose(per, z)
    # counts become shares of the decision's largest, the distance a 10 ft multiple
    counts = [MODEL_FEATURES.index(f) for f in ("task_overlap", "same_layer_robots_after")]
    assert (z[:, counts] <= 1 + 1e-12).all()
    ft = MODEL_FEATURES.index("task_nearest_other_ft")
    assert np.allclose(z[:, ft], x[:, ft] / 10.0)


def test_fit__learns_a_planted_rule_and_picks_the_best_on_held_out_decisions(synthetic):
    x, y, g = _decisions(200, 2)
    hits = [y[g == d][int(np.argmin(synthetic.predict(x[g == d])))] == 0 for d in range(200)]
    assert np.mean(hits) > 0.9


def test_predict__numpy_forward_matches_torch_argmin(synthetic):
    x, _, g = _decisions(100, 3)
    for d in range(100):
        a, b = synthetic.predict(x[g == d]), synthetic.predict_torch(x[g == d])
        assert np.argmin(a) == np.argmin(b)
        assert np.allclose(a, b, atol=1e-4)
    # equal candidates tie exactly: the first row (the base heuristic's outcome) is played
    same = decision_features(np.repeat(x[:1, :len(FEATURES)], 3, axis=0))
    for scores in (synthetic.predict(same), synthetic.predict_torch(same)):
        assert np.argmin(scores) == 0 and len(set(scores.tolist())) == 1


_DETERMINISM = """
import hashlib
import numpy as np
from assemblyzoo.policies.neural_scorer import NeuralPerDecisionPolicy
rng = np.random.default_rng(4)
x, y = rng.uniform(0, 1, (240, 54)), rng.uniform(0, 1, 240)
g = np.repeat(np.arange(60), 4)
y = y - np.minimum.reduceat(y, np.arange(0, 240, 4)).repeat(4)
p = NeuralPerDecisionPolicy(hidden=16, heads=2, epochs=3, random_state=7).fit(x, y, g)
print(hashlib.sha256(b"".join(p.weights_[k].tobytes() for k in sorted(p.weights_))).hexdigest())
"""


@pytest.mark.slow
def test_fit__same_seed_and_data_give_bit_identical_weights_in_two_processes():
    """Two fresh interpreters (about 6 s each to import torch and the package)."""
    runs = [subprocess.Popen([sys.executable, "-c", _DETERMINISM], stdout=subprocess.PIPE,
                             text=True) for _ in range(2)]
    digests = {r.communicate()[0].strip() for r in runs}
    assert all(r.returncode == 0 for r in runs)
    assert len(digests) == 1 and len(next(iter(digests))) == 64
    # and this process (whatever its torch thread count) fits the same weights
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(_DETERMINISM, {})
    assert out.getvalue().strip() in digests


def test_fit__restores_the_callers_torch_threads():
    import torch

    x, y, g = _decisions(10, 5)
    old = torch.get_num_threads()
    NeuralPerDecisionPolicy(**dict(SMALL, epochs=1), threads=2).fit(x, y, g)
    assert torch.get_num_threads() == old
    with pytest.raises(ValueError, match="group"):
        NeuralPerDecisionPolicy().fit(x, y)


def test_file__round_trips_to_identical_predictions(synthetic, tmp_path):
    path = tmp_path / "neural.json"
    synthetic.save(path)
    doc = json.loads(path.read_text())
    assert doc["learner"] == "neural" and doc["version"] == 2
    assert doc["architecture"]["hidden"] == 16 and "training" in doc and "assemblyzoo" in doc
    back = NeuralPerDecisionPolicy.load(path)
    x, _, g = _decisions(30, 6)
    for d in range(30):
        assert np.array_equal(synthetic.predict(x[g == d]), back.predict(x[g == d]))
    assert back.to_dict()["weights"] == doc["weights"]


def _bad_weight(doc: dict, name: str, **change) -> dict:
    out = json.loads(json.dumps(doc))
    out["weights"][name].update(change)
    return out


def test_from_dict__rejects_bad_shapes_nonfinite_weights_and_unknown_learners(synthetic):
    doc = synthetic.to_dict()
    w = doc["weights"]["head.weight"]
    nan = np.frombuffer(base64.b64decode(w["data"]), "<f4").copy()
    nan[3] = np.nan
    arch = dict(doc["architecture"], hidden=32)
    for bad, match in (
            (_bad_weight(doc, "head.weight", shape=[2, 16]), r"weights\.head\.weight\.shape"),
            (_bad_weight(doc, "head.weight", data=base64.b64encode(nan.tobytes()).decode()),
             r"weights\.head\.weight\.data\[3\]: a finite"),
            (_bad_weight(doc, "head.weight", data="###"), r"weights\.head\.weight\.data"),
            (_bad_weight(doc, "head.weight", dtype="float64"), r"weights\.head\.weight\.dtype"),
            (dict(doc, architecture=arch), r"weights\.encoder\.0\.weight\.shape"),
            (dict(doc, architecture=dict(doc["architecture"], heads=3)), "heads"),
            (dict(doc, architecture=dict(doc["architecture"], lr=-1.0)), r"architecture\.lr"),
            (dict(doc, weights={}), "weights"),
            (dict(doc, extra=1), "extra: unknown key"),
            (dict(doc, candidates=[40]), "heuristic ids")):
        with pytest.raises(ValueError, match=match) as err:
            policy_from_dict(bad)
        assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="learner: 'svm' is not one") as err:
        policy_from_dict(dict(doc, learner="svm"))
    assert "\n" not in str(err.value)


@pytest.fixture(scope="module")
def real():
    """Both learners on two ch5-1 cases: the neural one by DAgger (which hands ``fit`` each
    row's decision), the forest on the same rows."""
    problems = [generate_case("ch5-1", 500 + s).problem for s in range(2)]
    neural, rows, added = dagger(spia_process(problems), range(2),
                                 NeuralPerDecisionPolicy(epochs=5), iterations=2)
    assert len(added) == 2 and neural.n_rows_ == len(rows.y) == sum(added)
    x, y = rows.arrays()
    return neural, PerDecisionPolicy(n_estimators=3).fit(x, y, np.asarray(rows.group))


def test_neural_policy__plays_a_whole_real_case_and_drills_every_task(real):
    neural, _ = real
    p = generate_case("ch5-1", 502).problem
    result, choices = neural.play(p)
    assert result.complete and separation_violations(result.timelines, p.threshold) == 0
    done = sorted(int(t) for tl in result.timelines for t in tl.task[tl.kind == TASK])
    assert done == list(range(len(p.cities)))
    assert all(0 <= k < 32 for k in choices)


def test_policy_from_dict__dispatches_on_the_learner(real, tmp_path):
    neural, trees = real
    doc = trees.to_dict()
    assert "learner" not in doc  # the extra-trees file is unchanged
    assert isinstance(policy_from_dict(doc), PerDecisionPolicy)
    assert isinstance(policy_from_dict(dict(doc, learner="extra-trees")), PerDecisionPolicy)
    assert isinstance(policy_from_dict(neural.to_dict()), NeuralPerDecisionPolicy)
    for pol in (neural, trees):
        pol.save(tmp_path / "p.json")
        back = load_per_decision_policy(tmp_path / "p.json")
        assert type(back) is type(pol)
        p = generate_case("ch5-1", 502).problem
        assert back.play(p)[1] == pol.play(p)[1]


def test_neural_policy_file__drives_wing_auction_v0_as_it_plays_alone(real, tmp_path):
    """``evaluate --policy FILE``'s policy of a neural file on the PettingZoo env gives the
    schedule the policy makes on the same case by itself."""
    from tests.policy_files import env_and_alone

    neural, _ = real
    act, final, alone = env_and_alone(neural, tmp_path / "neural.json")
    assert act.envs == ("wing_auction_v0",) and act.is_file
    assert final == pytest.approx(alone)
