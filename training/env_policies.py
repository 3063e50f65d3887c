"""Baseline and saved policies for every environment (issue: environments, item 6; issue 15).

A policy maps (env, observation) to an action. ``fixed:K`` always plays action K; ``sbs``
plays the single best heuristic of the env's profile on the default training cases
(``training/single_best.py``: cases 200..399 of dataset seed 0, those of ``train
per-decision``; it says which id and why, ``EnvPolicy.info``); ``random`` picks uniformly among
the unmasked actions with its own seeded generator; ``alg1`` follows seed A Algorithm 1's own
ordering where the env offers it as ``baseline_action``; a ``.json`` file is a selector
(``train selector``) or a per-decision policy (``train per-decision``); a ``.zip`` file an SB3
model (``train rl``).

Before its first episode, :func:`assemblyzoo.training.evaluate.evaluate` checks the policy
against the env it drives (:meth:`EnvPolicy.check`): a policy whose actions mean nothing
there raises ``UsageError`` with one line naming the policy, the env and what is valid there.
Then :func:`check_origin` compares where a policy file came from (``policies/origin.py``: the
profile and size rung it was trained on) with the env: a mismatch is a ``UsageError`` unless
allowed (``evaluate --allow-mismatch``), and then a warning, as is a file that does not say.

WH = WingHeuristic-v0, WA = wing_auction_v0, CA = ChairAnytime-v0, CS = chair_assembly_v0,
WM = wing_mobility_v0:

======================  ==========  ==========  ======  =============  ======
policy                  WH          WA          CA      CS             WM
======================  ==========  ==========  ======  =============  ======
``fixed:K``             K in 0..31  K in 0..31  no (1)  K in 0..1 (2)  no (3)
``sbs``                 yes         yes         no      no             no
``random``              yes         yes         yes     yes            yes
``alg1``                no          no          yes     no (4)         no
selector ``.json``      yes         no          no      no             no
per-decision ``.json``  no          yes         no      no             no
SB3 ``.zip``            (5)         (5)         (5)     (5)            (5)
======================  ==========  ==========  ======  =============  ======

(1) Its action is a transfer-constraint slot (0 = STOP), not a heuristic or an alternative.
(2) 0 = always regrasp, 1 + k = always transfer through alternative k, for the k every
potential transfer of the env's problem has (the chair: k = 0 only).
(3) Its action is a base-offset index that only the first-to-finish robot may choose.
(4) Alg. 1 orders transfer constraints, ChairAnytime-v0's action; chair_assembly_v0 has no
``baseline_action``.
(5) Only the env it was trained on: the model's observation shape and number of actions must
be the env's, and the env its ``assemblyzoo.json`` entry names (``training/sb3_files.py``; in
older files the ``evaluation.json`` that ``train rl`` writes beside ``model.zip``) must be it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from assemblyzoo.errors import UsageError
from assemblyzoo.policies.origin import MOCK_RUNG
from assemblyzoo.training.env_policies_check import (
    CHAIR_ANYTIME,
    HEURISTIC_ENVS,
    WING_HEURISTIC,
    EnvPolicy,
    _action_count,
    _observation_shape,
    _refuse,
    env_name,
    env_rung,
)
from assemblyzoo.training.env_policies_check import VALID_POLICIES as VALID_POLICIES
from assemblyzoo.training.env_policies_check import Policy as Policy
from assemblyzoo.training.env_policies_check import check_origin as check_origin
from assemblyzoo.training.env_policies_check import check_policy as check_policy


def _mask(obs: Any, env: Any) -> np.ndarray | None:
    if isinstance(obs, dict) and "action_mask" in obs:
        return np.asarray(obs["action_mask"], dtype=bool)
    masks = getattr(env, "action_masks", None)
    return None if masks is None else np.asarray(masks(), dtype=bool)


def _fixed(name: str, k: int) -> EnvPolicy:
    def check(env: str, unwrapped: Any) -> None:
        if env == "chair_assembly_v0":
            transfers = unwrapped.problem.csp.transfers
            top = min(len(t.alternatives) for t in transfers)
            if k > top:
                raise _refuse(name, env, f"alternative {k - 1} is missing at some of the "
                                         f"{len(transfers)} potential transfers (fixed:0.."
                                         f"{top} exist at every one)")
        if not k < _action_count(unwrapped):
            raise _refuse(name, env, f"{k} is outside its {_action_count(unwrapped)} actions")

    def fixed(env: Any, obs: Any) -> int:
        """k, or the pass of an agent that does not act now (its mask's only action)."""
        mask = _mask(obs, env)
        if mask is not None and not mask[k] and mask.sum() == 1:
            return int(np.flatnonzero(mask)[0])
        return k

    return EnvPolicy(name, fixed, (*HEURISTIC_ENVS, "chair_assembly_v0"),
                     "its action is not a heuristic id or an alternative", check)


def _sbs(profile: str | None) -> EnvPolicy:
    """The SBS of the env's profile (or ``profile``) on the default training cases
    (``training/single_best.py``), computed by ``check`` before any timed loop."""
    from assemblyzoo.training.single_best import default_note, single_best

    chosen: dict[str, Any] = {}

    def prepare(name: str, env: Any) -> None:
        from assemblyzoo.training.single_best import DEFAULT_CASES, TrainingCases

        cases = TrainingCases(DEFAULT_CASES.seed, DEFAULT_CASES.first_case,
                              DEFAULT_CASES.n_cases, env_rung(env) or MOCK_RUNG)
        chosen["sbs"] = single_best(str(profile or getattr(env, "profile", "ch5-1")), cases)

    def play(env: Any, obs: Any) -> int:
        if "sbs" not in chosen:
            prepare("", env)
        return int(chosen["sbs"].heuristic)

    def info() -> dict[str, Any]:
        best = chosen.get("sbs")
        return {} if best is None else {"sbs": best.to_dict(), "note": default_note(best)}

    return EnvPolicy("sbs", play, HEURISTIC_ENVS, "its action is not a SPIA heuristic id",
                     prepare, info=info)


def _random(seed: int) -> EnvPolicy:
    rng = np.random.default_rng(seed)

    def random_policy(env: Any, obs: Any) -> int:
        mask = _mask(obs, env)
        if mask is None:
            return int(rng.integers(env.action_space.n))
        return int(rng.choice(np.flatnonzero(mask)))

    return EnvPolicy("random", random_policy)


def _alg1() -> EnvPolicy:
    def alg1(env: Any, obs: Any) -> Any:
        base = getattr(env, "baseline_action", None)
        if base is None:
            raise ValueError("policy alg1 needs an env with baseline_action() (ChairAnytime-v0)")
        return base()

    def check(name: str, env: Any) -> None:
        if not callable(getattr(env, "baseline_action", None)):
            raise _refuse("alg1", name, f"it has no baseline_action (Alg. 1's own choice; "
                                        f"{CHAIR_ANYTIME} has)")

    return EnvPolicy("alg1", alg1, check_env=check)


def make_policy(name: str, seed: int = 0, profile: str | None = None) -> EnvPolicy:
    """The policy called ``name`` (``fixed:K``, ``sbs``, ``random``, ``alg1``, a ``.json``
    policy file or a ``.zip`` SB3 model); ``profile`` is sbs's (None: the env's)."""
    if name.startswith("fixed:"):
        text = name.split(":", 1)[1]
        if not text.isdigit() or not 0 <= int(text) < 32:
            raise UsageError(f"policy {name!r}: fixed:K needs an integer K in 0..31 (a "
                             "heuristic id, or 0 / 1 + k on chair_assembly_v0)")
        return _fixed(name, int(text))
    if name == "sbs":
        return _sbs(profile)
    if name == "random":
        return _random(seed)
    if name == "alg1":
        return _alg1()
    if name.endswith(".json"):
        return policy_file(name)
    if name.endswith(".zip"):
        return sb3_file(name)
    raise UsageError(f"unknown policy {name!r}: use fixed:K, sbs, random, alg1, a policy "
                     f"file (.json: `train selector` or `train per-decision`) or an SB3 "
                     f"model (.zip: `train rl`)")


def policy_file(path: str) -> EnvPolicy:
    """A JSON policy file, by its ``format``: a selector (``train selector``) on
    WingHeuristic-v0, or a per-decision policy (``train per-decision``) on wing_auction_v0."""
    if not Path(path).is_file():
        raise UsageError(f"policy file {path} does not exist")
    try:
        fmt = json.loads(Path(path).read_text()).get("format")
    except (json.JSONDecodeError, AttributeError, UnicodeDecodeError) as exc:
        raise UsageError(f"policy file {path} is not a JSON object ({exc})") from None
    if fmt == "assemblyzoo-selector-policy":
        return selector_file(path)
    return per_decision_file(path)


def _read_error(path: str, exc: Exception) -> UsageError:
    """A policy file that does not validate: one line naming the file and the field."""
    return UsageError(f"policy file {path}: {exc}", hint="write it again with this version's "
                      "`assemblyzoo train`")


def selector_file(path: str) -> EnvPolicy:
    """A selector policy file on WingHeuristic-v0: the heuristic it selects from the case's
    seven characteristic variables (Table 5.3), as ``train selector`` fitted it."""
    from assemblyzoo.envs.wing.features import characteristic_variables
    from assemblyzoo.errors import ScenarioError
    from assemblyzoo.policies.features import feature_columns
    from assemblyzoo.policies.persistence import load_policy

    try:
        selector = load_policy(path)
    except (ScenarioError, ValueError) as exc:
        raise _read_error(path, exc) from None
    label = f"selector file {path}"

    def select(env: Any, obs: Any) -> int:
        case = getattr(env, "case", None)
        if case is None or not hasattr(case, "problem") or hasattr(env, "core"):
            raise ValueError("a selector policy file drives assemblyzoo/WingHeuristic-v0 only")
        return int(selector.select(characteristic_variables(case)[None, :])[0])

    def check(name: str, env: Any) -> None:
        n_feat, n = int(selector.n_features_in_), len(feature_columns())
        if n_feat != n:
            raise _refuse(label, name, f"it reads {n_feat} features, the env's cases have "
                                       f"{n} characteristic variables")
        if int(selector.n_heuristics_) > _action_count(env):
            raise _refuse(label, name, f"it chooses among {selector.n_heuristics_} heuristics, "
                                       f"the env has {_action_count(env)}")

    return EnvPolicy(label, select, (WING_HEURISTIC,), "a selector picks one heuristic per "
                     "case from the case's features (train selector)", check,
                     getattr(selector, "origin_", None), True)


def sb3_file(path: str) -> EnvPolicy:
    """An SB3 / sb3-contrib model zip (``train rl``, or the per-decision MaskablePPO of
    ``bench per-decision``): its greedy action on the observation, masked when the env
    gives a mask."""
    from assemblyzoo.training.sb3_files import check_model_zip, read_origin

    if not Path(path).is_file():
        raise UsageError(f"model file {path} does not exist")
    label = f"SB3 model {path}"
    check_model_zip(path, label)
    zip_env, origin = read_origin(path, label)
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import DQN, PPO

    model: Any = None
    for cls in (MaskablePPO, PPO, DQN):
        try:
            model = cls.load(path, device="cpu")
            break
        except (KeyError, ValueError, TypeError, AttributeError, RuntimeError, AssertionError,
                EOFError, OSError):
            continue
    if model is None:
        raise UsageError(f"{label} is not an SB3 model this version can load")
    masked = isinstance(model, MaskablePPO)
    trained_on = env_name(zip_env) if zip_env else _trained_env(Path(path))
    source = "its assemblyzoo.json" if zip_env else "evaluation.json"

    def act(env: Any, obs: Any) -> int:
        x = obs["observation"] if isinstance(obs, dict) else obs
        kw: dict[str, Any] = {}
        mask = _mask(obs, env)
        if masked and mask is not None:
            kw["action_masks"] = mask
        action, _ = model.predict(np.asarray(x), deterministic=True, **kw)
        return int(action)

    def check(name: str, env: Any) -> None:
        if trained_on is not None and trained_on != name:
            raise _refuse(label, name, f"it was trained on {trained_on} ({source})")
        want = (tuple(model.observation_space.shape), int(model.action_space.n))
        have = (_observation_shape(env), _action_count(env))
        if want != have:
            raise _refuse(label, name, f"it was trained on observations of shape {want[0]} "
                                       f"and {want[1]} actions, the env has {have[0]} and "
                                       f"{have[1]}")

    return EnvPolicy(label, act, check_env=check, origin=origin, is_file=True)


def _trained_env(path: Path) -> str | None:
    """The env ``train rl`` named in the evaluation.json beside its model.zip, if any."""
    beside = path.with_name("evaluation.json")
    if path.name != "model.zip" or not beside.is_file():
        return None
    try:
        env = json.loads(beside.read_text()).get("args", {}).get("env")
    except (json.JSONDecodeError, AttributeError, UnicodeDecodeError):
        return None
    return env_name(env) if isinstance(env, str) else None


def per_decision_file(path: str) -> EnvPolicy:
    """A per-decision policy file (``assemblyzoo train per-decision``) on ``wing_auction_v0``:
    the acting robot plays the heuristic the policy picks for the auction's next decision."""
    from assemblyzoo.policies.per_decision_files import load_per_decision_policy

    if not Path(path).is_file():
        raise UsageError(f"policy file {path} does not exist")
    try:
        policy = load_per_decision_policy(path)
    except (ValueError, UnicodeDecodeError) as exc:
        raise _read_error(path, exc) from None

    def play(env: Any, obs: Any) -> int:
        core = getattr(env, "core", None)
        if core is None or not hasattr(core, "auction"):
            raise ValueError("a per-decision policy file drives wing_auction_v0 only")
        return policy.choose(core.auction)[1]

    return EnvPolicy(f"per-decision file {path}", play, ("wing_auction_v0",),
                     "a per-decision policy picks the heuristic of each SPIA bidding round "
                     "(train per-decision)", origin=policy.origin, is_file=True)
