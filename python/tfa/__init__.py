"""tfa: the transfemoral-amputee gait environment of tfa's native Rust simulator, for Gymnasium.

    import gymnasium as gym
    import tfa  # registers tfa/TransfemoralAmputee-v0

    env = gym.make("tfa/TransfemoralAmputee-v0", obs="complete", categories=5)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

``categories=K`` gives the thesis's categorical action (``MultiDiscrete([K] * 17)``: category k of
a control is ``lo + k·(hi − lo)/(K − 1)``), ``categories=None`` the controls themselves
(``Box(lo, hi)``: 15 muscle excitations, then the knee and ankle actuator controls).
:class:`TfaVectorEnv` steps N environments in Rust threads. Errors are :class:`TfaError`
(a ``ValueError``) with the messages of the ``tfa`` command line.
"""

from __future__ import annotations

import gymnasium

from ._native import DEFAULT_ROOT, Learner, Spec, TfaError, Worker, ppo_config, reference_episode, share
from .env import TransfemoralAmputeeEnv, make_spec
from .vector import TfaVectorEnv

ENV_ID = "tfa/TransfemoralAmputee-v0"

__all__ = [
    "DEFAULT_ROOT",
    "ENV_ID",
    "Learner",
    "Spec",
    "TfaError",
    "TfaVectorEnv",
    "TransfemoralAmputeeEnv",
    "Worker",
    "make_spec",
    "ppo_config",
    "reference_episode",
    "register_envs",
    "share",
]


def register_envs() -> None:
    """Registers ``tfa/TransfemoralAmputee-v0`` (done on import; idempotent).

    The environment truncates its own episodes (``max_episode_steps`` of the configuration, or the
    end of the imitation data), so no ``TimeLimit`` wrapper is added.
    """
    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(
        id=ENV_ID,
        entry_point="tfa.env:TransfemoralAmputeeEnv",
        vector_entry_point="tfa.vector:TfaVectorEnv",
        disable_env_checker=False,
    )


register_envs()
