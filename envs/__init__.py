"""The MDPs of Islam (2015) as Gymnasium environments.

R. Islam, "Improving Convergence of Deterministic Policy Gradient Algorithms in Reinforcement
Learning", UCL, 2015, §3.2. Importing this package registers:

- ``ToyMDP-v0``: the Toy MDP with the thesis's three local blobs (§3.2.1), 20 steps;
- ``ToyMDPNoBlobs-v0``: the same chain with only the goal reward, 20 steps;
- ``GridWorldMDP-v0``: the continuous Grid World (§3.2.2), 50 steps;
- ``CartPoleMDP-v0``: the cart-pole swing-up (§3.2.3), 100 steps.

``gym.make("sb3_dpg_envs:ToyMDP-v0")`` imports the package itself, so it works without a prior
``import sb3_dpg_envs``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from .base import BatchMDP
from .cart_pole import CartPoleMDP
from .grid_world import GridWorldMDP
from .toy import ToyMDP

__all__ = ["THESIS_ENV_IDS", "BatchMDP", "CartPoleMDP", "GridWorldMDP", "ToyMDP"]

_REGISTRATIONS: tuple[tuple[str, str, int, dict[str, Any]], ...] = (
    ("ToyMDP-v0", "sb3_dpg_envs.toy:ToyMDP", ToyMDP.horizon, {}),
    ("ToyMDPNoBlobs-v0", "sb3_dpg_envs.toy:ToyMDP", ToyMDP.horizon, {"blob_centres": (), "blob_weights": ()}),
    ("GridWorldMDP-v0", "sb3_dpg_envs.grid_world:GridWorldMDP", GridWorldMDP.horizon, {}),
    ("CartPoleMDP-v0", "sb3_dpg_envs.cart_pole:CartPoleMDP", CartPoleMDP.horizon, {}),
)

#: Registered ids of the thesis's MDPs.
THESIS_ENV_IDS: tuple[str, ...] = tuple(env_id for env_id, *_ in _REGISTRATIONS)

for _env_id, _entry_point, _horizon, _kwargs in _REGISTRATIONS:
    # A reload (or importing under two names) must not trip gymnasium's re-registration warning.
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point=_entry_point, max_episode_steps=_horizon, kwargs=_kwargs)
