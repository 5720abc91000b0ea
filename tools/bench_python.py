#!/usr/bin/env python3
"""Python overhead of the tfa Gymnasium environments: environment steps/s through Python (one
``TransfemoralAmputeeEnv``; ``TfaVectorEnv`` of N environments) against ``gait_env::VecEnv``
stepping the same environments with the same actions entirely in Rust
(``tfa._native.rust_vec_env_seconds``), in the same process, one after the other per round.

    python tools/bench_python.py [--envs 10 --threads 2 --steps 200 --rounds 3 --seed 0]

Actions: the thesis's categorical action (5 categories per control), drawn uniformly once with
``--seed`` (random controls: episodes end by falls, so resets are included). Prints the median
steps/s of each path and the ratio ``python / rust`` (1.0 = no overhead).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import tfa
from tfa import _native


def category_controls(spec: tfa.Spec, k: np.ndarray, categories: int) -> np.ndarray:
    low, high = (np.array(r) for r in zip(*spec.control_ranges))
    return (low + k * (high - low) / (categories - 1)).astype(np.float32)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, default=10, help="environments of the vectorised runs (thesis 10)")
    p.add_argument("--threads", type=int, default=None, help="Rust threads (default: one per core)")
    p.add_argument("--steps", type=int, default=200, help="steps per round")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    spec = tfa.make_spec()
    rng = np.random.default_rng(args.seed)
    n, a, k = args.envs, spec.action_len, 5
    vec_actions = rng.integers(0, k, size=(args.steps, n, a))
    vec_controls = category_controls(spec, vec_actions, k).reshape(args.steps, n * a)
    one_actions = vec_actions[:, 0]
    one_controls = np.ascontiguousarray(vec_controls[:, :a])

    results: dict[str, list[float]] = {"python_single": [], "rust_single": [], "python_vec": [], "rust_vec": []}
    for _ in range(args.rounds):
        env = tfa.TransfemoralAmputeeEnv(categories=k, spec=spec)
        env.reset(seed=args.seed)
        start = time.perf_counter()
        for action in one_actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        results["python_single"].append(args.steps / (time.perf_counter() - start))
        results["rust_single"].append(args.steps / _native.rust_vec_env_seconds(spec, one_controls, 1, 1, args.seed))

        venv = tfa.TfaVectorEnv(num_envs=n, categories=k, spec=spec, threads=args.threads)
        venv.reset(seed=args.seed)
        start = time.perf_counter()
        for actions in vec_actions:
            venv.step(actions)
        results["python_vec"].append(n * args.steps / (time.perf_counter() - start))
        seconds = _native.rust_vec_env_seconds(spec, vec_controls, n, args.threads, args.seed)
        results["rust_vec"].append(n * args.steps / seconds)

    median = {name: statistics.median(v) for name, v in results.items()}
    for name, value in median.items():
        print(f"{name}_steps_per_s={value:.0f}")
    print(f"single_ratio_python_to_rust={median['python_single'] / median['rust_single']:.3f}")
    print(f"vec_ratio_python_to_rust={median['python_vec'] / median['rust_vec']:.3f}")


if __name__ == "__main__":
    main()
