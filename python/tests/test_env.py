"""The Gymnasium environment: the checker, bit-identity with Rust's GaitEnv, and error messages."""

from __future__ import annotations

import os
import pathlib
import subprocess

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tfa

ROOT = pathlib.Path(__file__).resolve().parents[2]
TFA_BIN = ROOT / "target" / "release" / "tfa"
# Random controls make the model fall within ~100 steps; enough steps to reach an episode end.
STEPS = 300


@pytest.fixture(scope="module")
def spec() -> tfa.Spec:
    return tfa.make_spec(obs="complete", root=ROOT)


def test_registered_and_spaces(spec: tfa.Spec) -> None:
    env = gym.make(tfa.ENV_ID, obs="complete", categories=5, root=ROOT)
    assert env.action_space == gym.spaces.MultiDiscrete([5] * 17)
    assert env.observation_space.shape == (91,) and env.observation_space.dtype == np.float32
    env.close()
    box = tfa.TransfemoralAmputeeEnv(categories=None, spec=spec).action_space
    low, high = zip(*spec.control_ranges)
    assert isinstance(box, gym.spaces.Box) and box.shape == (17,)
    np.testing.assert_array_equal(box.low, np.float32(low))
    np.testing.assert_array_equal(box.high, np.float32(high))
    assert spec.control_names[-2:] == ["knee_actuator", "ankle_actuator"]
    reduced = tfa.make_spec(obs="reduced", root=ROOT)
    assert reduced.obs_len == 46 and reduced.obs == "reduced"


@pytest.mark.parametrize("categories", [5, None])
def test_gymnasium_env_checker(spec: tfa.Spec, categories) -> None:
    env = tfa.TransfemoralAmputeeEnv(categories=categories, spec=spec)
    check_env(env, skip_render_check=True)
    env.close()


def category_controls(spec: tfa.Spec, k: np.ndarray, categories: int) -> np.ndarray:
    """What tfa train's categorical policy sends: lo + k·(hi − lo)/(K − 1) in f64, then f32."""
    low, high = (np.array(r) for r in zip(*spec.control_ranges))
    return (low + k * (high - low) / (categories - 1)).astype(np.float32)


def python_episode(env: tfa.TransfemoralAmputeeEnv, seed: int, actions: np.ndarray):
    obs, info = env.reset(seed=seed)
    assert info["frame"] == 0
    observations, rewards, labels = [obs], [], []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        observations.append(obs)
        rewards.append(reward)
        labels.append(info["status"])
        assert info["rwd_dense"] == reward == info["rwd_dict"]["total"]
        if terminated or truncated:
            assert info["episode_summary"]["l"] == len(rewards)
            assert info["episode_summary"]["r"] == pytest.approx(sum(rewards), rel=1e-12)
            assert (info["termination_reason"] is not None) == terminated
            break
    return np.stack(observations), np.array(rewards), labels


@pytest.mark.parametrize("categories", [5, None])
def test_seeded_episode_equals_rust_gaitenv(spec: tfa.Spec, categories) -> None:
    rng = np.random.default_rng(11)
    env = tfa.TransfemoralAmputeeEnv(categories=categories, spec=spec)
    if categories is None:
        low, high = zip(*spec.control_ranges)
        actions = rng.uniform(low, high, size=(STEPS, 17)).astype(np.float32)
        controls = actions
    else:
        actions = rng.integers(0, categories, size=(STEPS, 17))
        controls = category_controls(spec, actions, categories)
    obs, rewards, labels = python_episode(env, 3, actions)
    ref_obs, ref_rewards, ref_labels = tfa.reference_episode(spec, 3, controls)
    assert labels[-1] != "running", "the episode should end within the steps given"
    assert labels == ref_labels
    # Bit-identical: same bytes, not merely close.
    assert obs.dtype == ref_obs.dtype == np.float32
    assert obs.tobytes() == ref_obs.tobytes()
    assert rewards.tobytes() == ref_rewards.tobytes()


def test_vector_env_equals_single_envs(spec: tfa.Spec) -> None:
    n = 3
    venv = tfa.TfaVectorEnv(num_envs=n, categories=5, spec=spec, threads=2)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    rng = np.random.default_rng(5)
    actions = rng.integers(0, 5, size=(STEPS, n, 17))
    obs, _ = venv.reset(seed=9)
    assert obs.shape == (n, 91)
    # Environment i of the vector env is a single env seeded as tfa train seeds environment i; with
    # frame-0 starts every reset is the same state, so each column is one single-env episode.
    expected = []
    for i in range(n):
        e_obs, e_rewards, _ = python_episode(tfa.TransfemoralAmputeeEnv(categories=5, spec=spec), 0, actions[:, i])
        expected.append((e_obs, e_rewards))
    done_seen = np.zeros(n, dtype=bool)
    for t in range(STEPS):
        obs, rewards, terminated, truncated, infos = venv.step(actions[t])
        for i in np.flatnonzero(~done_seen):
            e_obs, e_rewards = expected[i]
            assert rewards[i] == e_rewards[t]
            last = terminated[i] or truncated[i]
            seen = infos["final_obs"][i] if last else obs[i]
            assert seen.tobytes() == e_obs[t + 1].tobytes()
            if last:
                assert infos["_episode_summary"][i] and infos["episode_summary"]["l"][i] == len(e_rewards)
                assert infos["_final_info"][i] and infos["final_info"]["rwd_dense"][i] == e_rewards[-1]
                # Auto-reset: the returned observation is the next episode's first.
                assert obs[i].tobytes() == e_obs[0].tobytes()
                done_seen[i] = True
        if done_seen.all():
            break
    assert done_seen.all()
    venv.close()


def test_gym_make_vec(spec: tfa.Spec) -> None:
    venv = gym.make_vec(tfa.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", spec=spec)
    obs, _ = venv.reset(seed=0)
    obs, rewards, terminated, truncated, infos = venv.step(venv.action_space.sample())
    assert obs.shape == (2, 91) and rewards.dtype == np.float64
    assert set(infos["rwd_dict"]) == {"goal", "position", "velocity", "end_effector", "imitation", "effort", "slip", "contact", "total"}
    venv.close()


def ends_like_cli(message: str, *args: str) -> None:
    """`tfa args` fails with a message ending in `message` (the environment's own, after the
    command's context); checked only where the binary is built (cargo build --release)."""
    if not TFA_BIN.is_file():
        return
    p = subprocess.run([str(TFA_BIN), *args], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode != 0
    assert p.stderr.strip().endswith(message), p.stderr


def raises(match_text: str, **kwargs) -> str:
    with pytest.raises(tfa.TfaError) as e:
        tfa.TransfemoralAmputeeEnv(**kwargs)
    message = str(e.value)
    assert match_text in message and "\n" not in message, message
    assert isinstance(e.value, ValueError)
    return message


def test_bad_arguments_raise_the_cli_messages(tmp_path: pathlib.Path) -> None:
    raises("observation layout `walking` (expected complete, reduced or augmented)", obs="walking", root=ROOT)
    raises("invalid training configuration: config field 'categories': 30 not in 2..=21", categories=30, root=ROOT)
    # The CLI names the flag that gave the value.
    ends_like_cli("--categories: 30 not in 2..=21 (config field 'categories')", "train", "--categories", "30", "--out", str(tmp_path / "never"))
    missing = tmp_path / "missing.csv"
    message = raises(str(missing), imitation=missing, root=ROOT)
    bad_env = tmp_path / "env.toml"
    text = (ROOT / "configs" / "env.toml").read_text().replace(f'imitation = "data/175-FIX.csv"', f'imitation = "{missing}"')
    bad_env.write_text(text)
    ends_like_cli(message, "env-check", "--config", str(bad_env), "--episodes", "1")
    bad_env.write_text(text.replace("goal_weight = 0.1", 'goal_weight = "high"'))
    message = raises(f"{bad_env}:", config=bad_env, root=ROOT)
    ends_like_cli(message, "env-check", "--config", str(bad_env), "--episodes", "1")
    raises("nope.toml: cannot read: No such file", config=tmp_path / "nope.toml", root=ROOT)


def test_bad_actions_raise(spec: tfa.Spec) -> None:
    env = tfa.TransfemoralAmputeeEnv(categories=5, spec=spec)
    env.reset(seed=0)
    with pytest.raises(tfa.TfaError, match=r"action 16 \(`ankle_actuator`\) is 5 \(expected a category in 0..5\)"):
        env.step(np.array([0] * 16 + [5]))
    with pytest.raises(tfa.TfaError, match=r"shape \(3,\) \(expected \(17,\)\)"):
        env.step(np.zeros(3, dtype=np.int64))
    cont = tfa.TransfemoralAmputeeEnv(categories=None, spec=spec)
    with pytest.raises(tfa.TfaError, match="call reset before step"):
        cont.step(np.zeros(17, dtype=np.float32))
    cont.reset(seed=0)
    with pytest.raises(tfa.TfaError, match=r"action 0 \(`.*`\) is NaN \(expected a finite number\)"):
        cont.step(np.full(17, np.nan, dtype=np.float32))
    # A float category is not rounded down, and a (1, 17) array is not a (17,) action.
    with pytest.raises(tfa.TfaError, match="not whole numbers"):
        env.step(np.full(17, 2.7))
    with pytest.raises(tfa.TfaError, match=r"shape \(1, 17\) \(expected \(17,\)\)"):
        env.step(np.zeros((1, 17), dtype=np.int64))
    env.step(np.full(17, 2.0))  # whole floats are categories
    env.close()
    with pytest.raises(tfa.TfaError, match="the environment is closed"):
        env.step(np.zeros(17, dtype=np.int64))


def test_a_bad_row_steps_no_vector_environment(spec: tfa.Spec) -> None:
    venv = tfa.TfaVectorEnv(num_envs=3, categories=None, spec=spec, threads=2)
    single = tfa.TransfemoralAmputeeEnv(categories=None, spec=spec)
    venv.reset(seed=4)
    single.reset(seed=tfa._native.env_seed(4, 0))
    controls = np.zeros((3, 17), dtype=np.float32)
    bad = controls.copy()
    bad[2, 5] = np.inf
    with pytest.raises(tfa.TfaError, match=r"environment 2: action 5 \(`.*`\) is inf"):
        venv.step(bad)
    # Environment 0 had not stepped: its next step is a fresh episode's first.
    obs, *_ = venv.step(controls)
    expected, *_ = single.step(controls[0])
    assert obs[0].tobytes() == expected.tobytes()


WALK_ENV = ROOT / "configs" / "walk_env.toml"


@pytest.fixture(scope="module")
def walk_spec() -> tfa.Spec:
    """An environment that draws its start frames (random_start) and start noise from the seed."""
    return tfa.make_spec(config=WALK_ENV, root=ROOT)


def test_seeds_repeat_and_differ(walk_spec: tfa.Spec) -> None:
    env = tfa.TransfemoralAmputeeEnv(spec=walk_spec)
    frames = lambda seed: [env.reset(seed=seed)[1]["frame"]] + [env.reset()[1]["frame"] for _ in range(4)]  # noqa: E731
    first = frames(7)
    assert frames(7) == first and frames(8) != first
    obs_a, _ = env.reset(seed=7)
    obs_b, _ = tfa.TransfemoralAmputeeEnv(spec=walk_spec).reset(seed=7)
    assert obs_a.tobytes() == obs_b.tobytes()
    # Unseeded copies draw their seeds from np_random: they do not replay one stream.
    starts = {tfa.TransfemoralAmputeeEnv(spec=walk_spec).reset()[1]["frame"] for _ in range(6)}
    assert len(starts) > 1, starts
    # Environment i of a vector env starts where a single env seeded env_seed(s, i) does.
    venv = tfa.TfaVectorEnv(num_envs=3, spec=walk_spec, threads=2)
    obs, _ = venv.reset(seed=7)
    for i in range(3):
        single, _ = tfa.TransfemoralAmputeeEnv(spec=walk_spec).reset(seed=tfa._native.env_seed(7, i))
        assert obs[i].tobytes() == single.tobytes()
    assert venv.np_random_seed == 7


def test_gymnasium_episode_statistics_wrappers(spec: tfa.Spec) -> None:
    env = gym.wrappers.RecordEpisodeStatistics(tfa.TransfemoralAmputeeEnv(spec=spec))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(STEPS):
        _, _, terminated, truncated, info = env.step(rng.integers(0, 5, 17))
        if terminated or truncated:
            assert info["episode"]["l"] == info["episode_summary"]["l"]
            break
    else:
        pytest.fail("no episode ended")
    venv = gym.wrappers.vector.RecordEpisodeStatistics(tfa.TfaVectorEnv(num_envs=2, spec=spec, threads=2))
    venv.reset(seed=0)
    for _ in range(STEPS):
        _, _, terminated, truncated, infos = venv.step(rng.integers(0, 5, (2, 17)))
        if (terminated | truncated).any():
            assert "episode" in infos and "episode_summary" in infos
            break
    else:
        pytest.fail("no episode ended")


def test_default_root_holds_the_models() -> None:
    assert (pathlib.Path(tfa.DEFAULT_ROOT) / "models" / "tfa_amputee.toml").is_file() or "TFA_ROOT" in os.environ
