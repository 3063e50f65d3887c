"""Every environment of assemblyzoo, registered in one place (docs/envs.md).

Gymnasium envs are registered under the ``assemblyzoo/`` namespace when ``assemblyzoo.envs``
is imported; PettingZoo envs are modules ``assemblyzoo.envs.<name>_v<N>``.
"""

from __future__ import annotations

import gymnasium

#: Gymnasium id -> entry point
GYMNASIUM_ENVS: dict[str, str] = {
    "assemblyzoo/WingHeuristic-v0": "assemblyzoo.envs.wing.heuristic_env:WingHeuristicEnv",
    "assemblyzoo/ChairAnytime-v0": "assemblyzoo.envs.chair.anytime_env:ChairAnytimeEnv",
}
#: PettingZoo env modules
PETTINGZOO_ENVS: tuple[str, ...] = (
    "assemblyzoo.envs.wing_auction_v0",
    "assemblyzoo.envs.wing_mobility_v0",
    "assemblyzoo.envs.chair_assembly_v0",
)


def register_envs() -> None:
    """Register the Gymnasium ids (idempotent)."""
    for env_id, entry_point in GYMNASIUM_ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, disable_env_checker=False)
