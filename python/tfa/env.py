"""``TransfemoralAmputeeEnv``: one tfa gait environment as a Gymnasium ``Env``."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _native

PathLike = Union[str, "os.PathLike[str]"]


def make_spec(
    obs: Optional[str] = "complete",
    config: Optional[PathLike] = None,
    imitation: Optional[PathLike] = None,
    model: Optional[PathLike] = None,
    predictor: Optional[PathLike] = None,
    root: Optional[PathLike] = None,
) -> _native.Spec:
    """Loads the environment shared by every copy (model, imitation data, observation layout).

    ``config`` is an environment file in ``configs/env.toml``'s format (default: the built-in
    thesis one); its relative paths start at ``root`` (default ``$TFA_ROOT``, else the clone the
    package was built from, else the working directory). ``obs``, ``imitation``, ``model`` and
    ``predictor`` (the muscle predictor of ``obs="augmented"``) override the configuration.
    """
    as_path = lambda p: None if p is None else os.fspath(p)  # noqa: E731
    return _native.Spec(
        obs=obs,
        config=as_path(config),
        imitation=as_path(imitation),
        model=as_path(model),
        predictor=as_path(predictor),
        root=as_path(root),
    )


def action_space(spec: _native.Spec, categories: Optional[int]) -> spaces.Space:
    """``MultiDiscrete([K] * 17)`` for ``categories=K`` (thesis), else ``Box`` over the controls."""
    if categories is not None:
        return spaces.MultiDiscrete(np.full(spec.action_len, categories, dtype=np.int64))
    low, high = (np.array(r, dtype=np.float32) for r in zip(*spec.control_ranges))
    return spaces.Box(low=low, high=high, dtype=np.float32)


def observation_space(spec: _native.Spec) -> spaces.Box:
    """``Box(-inf, inf, (obs_len,), float32)`` (Table A.1 values are unbounded in SI units)."""
    return spaces.Box(low=-np.inf, high=np.inf, shape=(spec.obs_len,), dtype=np.float32)


class TransfemoralAmputeeEnv(gymnasium.Env):
    """The thesis environment: 15 Thelen muscles and 2 prosthesis actuators on the 14-DOF model,
    imitating ``data/175-FIX.csv`` (reward Eq. 3.4–3.8), 10-ms steps.

    ``info`` follows MyoSuite: ``rwd_dict`` (reward terms: goal, position, velocity, end_effector,
    imitation, effort, slip, contact, total), ``rwd_dense`` (the reward), ``done`` (terminated); also ``status``,
    ``termination_reason`` (``pelvis_too_low`` | ``non_finite`` | ``pose_error`` | ``repeated_step``, else ``None``),
    ``step``, ``frame``, ``time`` and, on an episode's last step, ``episode`` (``r``, ``l``,
    ``start_frame``; Gymnasium's ``RecordEpisodeStatistics`` names).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        obs: str = "complete",
        categories: Optional[int] = 5,
        imitation: Optional[PathLike] = None,
        config: Optional[PathLike] = None,
        model: Optional[PathLike] = None,
        predictor: Optional[PathLike] = None,
        root: Optional[PathLike] = None,
        spec: Optional[_native.Spec] = None,
    ) -> None:
        self.tfa_spec = spec if spec is not None else make_spec(obs, config, imitation, model, predictor, root)
        self.categories = categories
        self._env = _native.Env(self.tfa_spec, categories=categories)
        self.action_space = action_space(self.tfa_spec, categories)
        self.observation_space = observation_space(self.tfa_spec)
        self._action_dtype = np.int64 if categories is not None else np.float32
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.tfa_spec.control_dt)}

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self._env.reset(seed)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.ascontiguousarray(action, dtype=self._action_dtype).reshape(-1)
        return self._env.step(action)

    def close(self) -> None:
        self._env = None
        super().close()
