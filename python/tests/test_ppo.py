"""tfa.Worker / tfa.Learner without Ray (the pieces examples/ray_ppo.py distributes)."""

from __future__ import annotations

import csv
import pathlib
import re
import subprocess

import numpy as np
import pytest

import tfa

ROOT = pathlib.Path(__file__).resolve().parents[2]
TFA_BIN = ROOT / "target" / "release" / "tfa"
SMALL = {"num_envs": 3, "num_steps": 16, "minibatch_size": 16, "hidden_width": 16, "iterations": 2}
TIMING = {"charts/SPS", "time/env_s", "time/inference_s", "time/update_s", "time/iteration_s"}


@pytest.fixture(scope="module")
def spec() -> tfa.Spec:
    return tfa.make_spec(obs="complete", root=ROOT)


def run(spec: tfa.Spec, workers: int, out: pathlib.Path) -> list[dict]:
    ppo = tfa.ppo_config(SMALL)
    learner = tfa.Learner(spec, ppo, checkpoint_every=1)
    pool = [tfa.Worker(spec, ppo, k, workers, threads=1) for k in range(workers)]
    assert [w.share for w in pool] == [tfa.share(3, workers, k) for k in range(workers)]
    history = []
    for iteration in range(1, learner.iterations + 1):
        if iteration > 1:
            for w in pool:
                w.set_weights(learner.weights())
        history.append(learner.learn([w.collect() for w in pool], 0.0))
        learner.save(out, checkpoint=True)
    assert pool[0].weights() != learner.weights()  # the last update is not broadcast yet
    return history


def test_one_and_two_workers(spec: tfa.Spec, tmp_path: pathlib.Path) -> None:
    one = run(spec, 1, tmp_path / "one")
    two = run(spec, 2, tmp_path / "two")
    for history in (one, two):
        assert [m["global_step"] for m in history] == [48.0, 96.0]
    # Worker 0 owns environments 0..2 with one worker, 0..1 with two: different rollouts.
    assert one[0]["losses/policy_loss"] != two[0]["losses/policy_loss"]
    with open(tmp_path / "one" / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == [1, 2]
    build = (tmp_path / "one" / "build.txt").read_text()
    assert re.fullmatch(r"trained by tfa\.Learner, 2 iterations: tfa \S+, commit \S+\n", build), build
    if TFA_BIN.is_file():
        reference = tmp_path / "train"
        flags = ["--workers", "3", "--steps", "16", "--minibatch", "16", "--hidden", "16", "--iterations", "2"]
        subprocess.run([str(TFA_BIN), "train", "--out", str(reference), *flags], cwd=ROOT, check=True, capture_output=True)
        with open(reference / "metrics.csv", newline="") as f:
            expected = list(csv.DictReader(f))
        strip = lambda table: [{k: v for k, v in r.items() if k not in TIMING} for r in table]  # noqa: E731
        assert strip(rows) == strip(expected)


def test_act_gives_category_controls(spec: tfa.Spec) -> None:
    worker = tfa.Worker(spec, tfa.ppo_config(SMALL), 0, 1, threads=1)
    obs, _ = tfa.TransfemoralAmputeeEnv(spec=spec).reset(seed=0)
    controls = np.array(worker.act([float(x) for x in obs] * 2))
    assert controls.shape == (2, 17)
    low, high = (np.array(r) for r in zip(*spec.control_ranges))
    # Each control is one of the 5 category values of its range.
    k = (controls - low) / (high - low) * 4
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    with pytest.raises(tfa.TfaError, match="expected rows of 91 values"):
        worker.act([0.0] * 5)


def test_bad_ppo_arguments(spec: tfa.Spec) -> None:
    with pytest.raises(tfa.TfaError, match="config field 'categories': 1 not in 2..=21"):
        tfa.ppo_config({"categories": 1})
    with pytest.raises(tfa.TfaError, match="num_stepz"):
        tfa.ppo_config({"num_stepz": 3})
    with pytest.raises(tfa.TfaError, match=r"^ppo\.num_steps: invalid type: floating point `1\.5`"):
        tfa.ppo_config({"num_steps": 1.5})
    with pytest.raises(tfa.TfaError, match="cannot give every worker one"):
        tfa.Worker(spec, tfa.ppo_config(SMALL), 0, 4)
    learner = tfa.Learner(spec, tfa.ppo_config(SMALL))
    with pytest.raises(tfa.TfaError, match="expected 3"):
        learner.learn([tfa.Worker(spec, tfa.ppo_config(SMALL), 0, 2, threads=1).collect()], 0.0)
    with pytest.raises(tfa.TfaError, match="controls: expected 34 columns"):
        tfa._native.rust_vec_env_seconds(spec, np.zeros((2, 17), dtype=np.float32), 2)
