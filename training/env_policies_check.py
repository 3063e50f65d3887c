"""What a policy of ``training/env_policies.py`` is and how it is checked against the env
it drives (docs/cli.md#evaluate): ``EnvPolicy`` (a named ``Policy`` with the env names it
may drive, what else it needs of the env, and where a policy file came from), the table of
valid policies per env as one line each (``VALID_POLICIES``), ``env_name``, ``check_policy``
(a policy whose actions mean nothing on the env raises ``UsageError`` naming the policy, the
env and what is valid there) and ``check_origin`` (a policy file's profile and size rung
against the env's, ``env_rung``). ``training/env_policies.py`` re-exports all of them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from assemblyzoo.errors import UsageError
from assemblyzoo.policies.origin import MOCK_RUNG, PolicyOrigin

Policy = Callable[[Any, Any], Any]

WING_HEURISTIC = "assemblyzoo/WingHeuristic-v0"
CHAIR_ANYTIME = "assemblyzoo/ChairAnytime-v0"
#: env name -> the policies valid there (the module docstring's table, as one line each)
VALID_POLICIES: dict[str, str] = {
    WING_HEURISTIC: "fixed:0..31, sbs, random, a selector file (.json), an SB3 model (.zip) "
                    "trained on it",
    "wing_auction_v0": "fixed:0..31, sbs, random, a per-decision policy file (.json), an SB3 "
                       "model (.zip) trained on it",
    CHAIR_ANYTIME: "alg1, random, an SB3 model (.zip) trained on it",
    "chair_assembly_v0": "fixed:0 (regrasp) or fixed:1 + k (transfer via alternative k), "
                         "random, an SB3 model (.zip) trained on it",
    "wing_mobility_v0": "random, an SB3 model (.zip) trained on it",
}
#: envs whose action is a SPIA heuristic id (fixed:K and sbs mean a heuristic there)
HEURISTIC_ENVS = (WING_HEURISTIC, "wing_auction_v0")


def env_name(env_id: str) -> str:
    """The name of ``env_id`` in the table: a Gymnasium id as is, a PettingZoo module by its
    last component (``assemblyzoo.envs.wing_auction_v0`` -> ``wing_auction_v0``)."""
    return env_id if "/" in env_id else env_id.rsplit(".", 1)[-1]


def _refuse(policy: str, env: str, why: str) -> UsageError:
    valid = VALID_POLICIES.get(env, "random")
    return UsageError(f"policy {policy!r} cannot drive {env}: {why}; valid there: {valid}",
                      hint="see the table in assemblyzoo.training.env_policies (issue 15)")


def _action_count(env: Any) -> int:
    space = (env.action_space(env.possible_agents[0]) if callable(env.action_space)
             else env.action_space)
    return int(space.n)


def _observation_shape(env: Any) -> tuple[int, ...]:
    """Shape of the observation a model reads (a Dict's ``"observation"``)."""
    import gymnasium

    space = (env.observation_space(env.possible_agents[0]) if callable(env.observation_space)
             else env.observation_space)
    if isinstance(space, gymnasium.spaces.Dict) and "observation" in space.spaces:
        space = space["observation"]
    return tuple(space.shape)


@dataclass(frozen=True)
class EnvPolicy:
    """A named policy: ``act(env, obs)`` is the action; ``envs`` the env names it may drive
    (None: any); ``check_env(name, env)`` what else the env must offer (raises UsageError);
    ``origin`` where a policy file came from (None: not a file, or a file that does not say:
    ``is_file``); ``info()`` after ``check``: what it plays, JSON-ready (sbs: ``{"sbs": the
    SingleBest record, "note": the id and why}``)."""

    name: str
    act: Policy
    envs: tuple[str, ...] | None = None
    why: str = ""
    check_env: Callable[[str, Any], None] | None = None
    origin: PolicyOrigin | None = None
    is_file: bool = False
    info: Callable[[], dict[str, Any]] | None = None

    def __call__(self, env: Any, obs: Any) -> Any:
        return self.act(env, obs)

    def check(self, env_id: str, env: Any) -> None:
        """UsageError unless this policy's actions mean something on ``env`` (the unwrapped
        env made from ``env_id``); also computes what it needs from that env (sbs: the
        profile's single best heuristic) so that no one-off cost falls in a timed loop."""
        name = env_name(env_id)
        if self.envs is not None and name not in self.envs:
            raise _refuse(self.name, name, self.why or f"it drives {', '.join(self.envs)} only")
        if self.check_env is not None:
            self.check_env(name, env)


def check_policy(policy: Policy, env_id: str, env: Any) -> None:
    """:meth:`EnvPolicy.check` for a named policy; a plain callable is the caller's own."""
    if isinstance(policy, EnvPolicy):
        policy.check(env_id, env)


def env_rung(env: Any) -> str | None:
    """The size rung of the cell an env's cases are on (the wing envs' ``rung``, the mock wing
    ``MOCK_RUNG`` for those without one; they have a ``profile``), None elsewhere."""
    if getattr(env, "profile", None) is None:
        return None
    return str(getattr(env, "rung", MOCK_RUNG))


def check_origin(policy: Policy, env_id: str, env: Any, allow_mismatch: bool = False
                 ) -> list[str]:
    """Compare a policy file's origin with the env it drives (``env``: unwrapped): a
    mismatch of profile or rung is a ``UsageError`` naming both, unless ``allow_mismatch``;
    returns the warnings (an allowed mismatch, a file that does not say where it came
    from)."""
    if not isinstance(policy, EnvPolicy) or not policy.is_file:
        return []
    name, profile = env_name(env_id), getattr(env, "profile", None)
    if policy.origin is None:
        return [] if profile is None else [
            f"{policy.name} does not say which cases it was trained on (an older file); not "
            f"checked against {name}'s {profile} cases"]
    why = policy.origin.mismatch(profile, env_rung(env))
    if why is None:
        return []
    if not allow_mismatch:
        raise UsageError(f"{policy.name} does not match {name}: {why}",
                         hint="evaluate it on its own cases (--profile, --rung), or add "
                              "--allow-mismatch to run it anyway")
    return [f"{policy.name} does not match {name}: {why} (--allow-mismatch)"]
