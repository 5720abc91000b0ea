"""examples/ray_ppo.py on a local Ray (skipped where Ray is not installed): 2 actors × 2
iterations write tfa train's run folder; 1 actor equals `tfa train` with the same flags."""

from __future__ import annotations

import csv
import importlib.util
import pathlib
import subprocess

import pytest

ray = pytest.importorskip("ray")

ROOT = pathlib.Path(__file__).resolve().parents[2]
TFA_BIN = ROOT / "target" / "release" / "tfa"
SMALL = ["--workers", "3", "--steps", "16", "--minibatch", "16", "--hidden", "16", "--iterations", "2"]
TIMING = {"charts/SPS", "time/env_s", "time/inference_s", "time/update_s", "time/iteration_s"}


def load_example():
    spec = importlib.util.spec_from_file_location("ray_ppo", ROOT / "examples" / "ray_ppo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def rows(path: pathlib.Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def without_timing(table: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in TIMING} for row in table]


def test_two_actors_two_iterations(local_ray, tmp_path: pathlib.Path) -> None:
    example = load_example()
    out = tmp_path / "ray2"
    history = example.train(example.parse_args(["--out", str(out), "--actors", "2", *SMALL]), log=lambda _: None)
    assert [m["iteration"] for m in history] == [1.0, 2.0]
    assert [m["global_step"] for m in history] == [48.0, 96.0]
    for f in ("config.toml", "metrics.csv", "checkpoint.bin", "learning_curve.png"):
        assert (out / f).is_file(), f
    table = rows(out / "metrics.csv")
    assert len(table) == 2 and "losses/approx_kl" in table[0]
    # A run folder is never overwritten.
    with pytest.raises(Exception, match="already holds a run"):
        example.train(example.parse_args(["--out", str(out), *SMALL]), log=lambda _: None)


def test_one_actor_equals_tfa_train(local_ray, tmp_path: pathlib.Path) -> None:
    if not TFA_BIN.is_file():
        pytest.skip(f"{TFA_BIN} not built (cargo build --release)")
    example = load_example()
    out = tmp_path / "ray1"
    example.train(example.parse_args(["--out", str(out), "--actors", "1", *SMALL]), log=lambda _: None)
    reference = tmp_path / "train"
    subprocess.run([str(TFA_BIN), "train", "--out", str(reference), *SMALL], cwd=ROOT, check=True, capture_output=True)
    assert without_timing(rows(out / "metrics.csv")) == without_timing(rows(reference / "metrics.csv"))
    # tfa eval reads the Ray run as one of its own (config.toml + checkpoint.bin).
    p = subprocess.run(
        [str(TFA_BIN), "eval", "--run", str(out), "--episodes", "1", "--out", str(tmp_path / "eval")],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert p.returncode == 0, p.stderr
