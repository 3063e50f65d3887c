"""Validation shared by every environment (docs/envs.md#invalid-actions): actions, render modes,
episode ends.

An action outside the space, of a non-integer type (bool, float, NaN, string, None, an array
that is not a scalar integer) raises ``ValueError`` before it reaches a planner; so does an
integer of any size outside the space (``2**70`` included: never ``OverflowError``). Stepping
a finished episode raises :class:`EpisodeEndedError`, in the Gymnasium envs, in the
PettingZoo parallel forms and, through :class:`StrictOrderEnforcingWrapper`, in the AEC forms
(PettingZoo's own ``OrderEnforcingWrapper`` only logs a warning there).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from assemblyzoo.errors import AssemblyZooError

__all__ = ["EpisodeEndedError", "StrictOrderEnforcingWrapper", "check_action",
           "check_render_mode", "ended_error"]

#: render modes of the PettingZoo envs: "human" prints the text view and returns None
PZ_RENDER_MODES = ["human", "ansi", "rgb_array"]


class EpisodeEndedError(AssemblyZooError, RuntimeError):
    """``step()`` on an episode that has terminated or truncated: call ``reset()`` first."""


def ended_error(env_name: str, started: bool = True) -> EpisodeEndedError:
    """The error of a step after the end of an episode of ``env_name`` (or, with ``started``
    False, before its first ``reset()``)."""
    if not started:
        return EpisodeEndedError(f"{env_name}: step() called before reset(); call reset() "
                                 "first")
    return EpisodeEndedError(f"{env_name}: step() called after the episode ended; call "
                             "reset() to start a new one")


def check_action(action: Any, n: int) -> int:
    """An integer action in ``0..n-1``; ValueError for None, bool, NaN, floats, arrays, strings
    and integers outside the space (of any size)."""
    if isinstance(action, bool | np.bool_) or action is None:
        raise ValueError(f"action must be an integer in 0..{n - 1}, got {action!r}")
    if isinstance(action, np.ndarray):
        if action.shape != () or not np.issubdtype(action.dtype, np.integer):
            raise ValueError(f"action must be a scalar integer, got array {action!r}")
        action = action.item()
    if not isinstance(action, int | np.integer):
        raise ValueError(f"action must be an integer in 0..{n - 1}, got {action!r}")
    if not 0 <= int(action) < n:
        raise ValueError(f"action {action} is outside Discrete({n})")
    return int(action)


def check_render_mode(render_mode: str | None, modes: list[str]) -> None:
    """ValueError unless ``render_mode`` is None or one of ``modes``."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")


class StrictOrderEnforcingWrapper(OrderEnforcingWrapper):
    """PettingZoo's order-enforcing wrapper, except that ``step()`` once every agent is done
    (the episode ended and each agent took its final ``step(None)``) raises
    :class:`EpisodeEndedError` instead of logging a warning."""

    def step(self, action: Any) -> None:
        if self._has_reset and not self.agents:
            raise ended_error(str(self.unwrapped.metadata.get("name", "env")))
        super().step(action)
