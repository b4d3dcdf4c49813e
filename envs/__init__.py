"""The MDPs of Islam (2015) as Gymnasium environments.

R. Islam, "Improving Convergence of Deterministic Policy Gradient Algorithms in Reinforcement
Learning", UCL, 2015, §3.2. Importing this package registers:

- ``ToyMDP-v0``: the Toy MDP with the thesis's three local blobs (§3.2.1), 20 steps;
- ``ToyMDPNoBlobs-v0``: the same chain with only the goal reward, 20 steps;
- ``GridWorldMDP-v0``: the continuous Grid World (§3.2.2), 50 steps;
- ``CartPoleMDP-v0``: the cart-pole swing-up (§3.2.3), 100 steps;
- ``<Name>SmallReward-v0``, ``<Name>LargeReward-v0``, ``<Name>WideAction-v0`` for each of
  ``ToyMDP``, ``GridWorldMDP``, ``CartPoleMDP``: rewards ×0.01, ×100, action box ×10
  (:mod:`sb3_dpg_envs.wrappers`);
- ``LQR1D-v0``, ``LQR2D-v0``, ``LQR4D-v0``, ``LQR-v0``: linear-quadratic regulators with a known
  optimal linear policy (:mod:`sb3_dpg_envs.lqr`), 50 steps;
- ``ToyMDPAsPublished-v0``, ``ToyMDPNoBlobsAsPublished-v0``, ``GridWorldMDPAsPublished-v0``,
  ``CartPoleMDPAsPublished-v0``: the MDPs as the author's MATLAB code ran them
  (:mod:`sb3_dpg_envs.as_published`).

``gym.make("sb3_dpg_envs:ToyMDP-v0")`` imports the package itself, so it works without a prior
``import sb3_dpg_envs``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from .as_published import REGISTRATIONS as _AS_PUBLISHED_REGISTRATIONS
from .base import BatchMDP
from .cart_pole import CartPoleMDP
from .grid_world import GridWorldMDP
from .lqr import LQR
from .lqr import REGISTRATIONS as _LQR_REGISTRATIONS
from .toy import ToyMDP
from .wrappers import REGISTRATIONS as _SCALED_REGISTRATIONS

__all__ = ["LQR", "THESIS_ENV_IDS", "BatchMDP", "CartPoleMDP", "GridWorldMDP", "ToyMDP"]

_REGISTRATIONS: tuple[tuple[str, str, int, dict[str, Any]], ...] = (
    ("ToyMDP-v0", "sb3_dpg_envs.toy:ToyMDP", ToyMDP.horizon, {}),
    ("ToyMDPNoBlobs-v0", "sb3_dpg_envs.toy:ToyMDP", ToyMDP.horizon, {"blob_centres": (), "blob_weights": ()}),
    ("GridWorldMDP-v0", "sb3_dpg_envs.grid_world:GridWorldMDP", GridWorldMDP.horizon, {}),
    ("CartPoleMDP-v0", "sb3_dpg_envs.cart_pole:CartPoleMDP", CartPoleMDP.horizon, {}),
)

#: Registered ids of the thesis's MDPs.
THESIS_ENV_IDS: tuple[str, ...] = tuple(env_id for env_id, *_ in _REGISTRATIONS)

# The rescaled MDPs keep their base MDP's time limit.
_HORIZONS = {env_id: horizon for env_id, _, horizon, _ in _REGISTRATIONS}
_REGISTRATIONS += tuple(
    (env_id, "sb3_dpg_envs.wrappers:make_scaled_env", _HORIZONS[base_id], kwargs)
    for env_id, base_id, kwargs in _SCALED_REGISTRATIONS
) + tuple((env_id, "sb3_dpg_envs.lqr:LQR", LQR.horizon, kwargs) for env_id, kwargs in _LQR_REGISTRATIONS)

# The MDPs as the author's code ran them (sb3_dpg_envs.as_published).
_REGISTRATIONS += _AS_PUBLISHED_REGISTRATIONS

for _env_id, _entry_point, _horizon, _kwargs in _REGISTRATIONS:
    # A reload (or importing under two names) must not trip gymnasium's re-registration warning.
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point=_entry_point, max_episode_steps=_horizon, kwargs=_kwargs)
