#!/usr/bin/env python3
"""PPO on Ray: rollout actors each own a tfa vectorised environment and the current policy; the
driver gathers their rollouts, runs tfa's own PPO update and broadcasts the weights.

    pip install ".[ray]"                                   # from the clone (README, "Python")
    python examples/ray_ppo.py --out runs/ray --actors 2   # local Ray, thesis hyper-parameters

Hyper-parameters are ``tfa train``'s (``configs/thesis.toml``'s ``[ppo]``; the flags below have
``tfa train``'s names) and the run folder is the one ``tfa train`` writes (``config.toml``,
``metrics.csv`` with the same columns, ``checkpoint.bin`` after iteration 1, every
``--checkpoint-every`` and at the end, ``learning_curve.png``), so ``tfa eval --run`` reads it. The
``--workers`` environments are split over the actors (``tfa.share``); with one actor the run
equals ``tfa train`` with the same flags (up to timing columns); with K actors the differences are
those of ``ppo::distributed`` (per-actor sampling streams, per-actor normaliser updates merged by
the learner). ``tfa train --resume`` can continue the run (its checkpoint has no environment
snapshot, so the environments restart their episodes).

Multi-node: start Ray on the head node (``ray start --head --port=6379``), join every other node
(``ray start --address=<head-ip>:6379``), each with this clone installed at the same path (or
``TFA_ROOT`` set), then run this script on the head with ``--address auto`` (or
``--address <head-ip>:6379`` from any node). Each actor asks Ray for ``--cpus-per-actor`` CPUs and
steps its environments on that many threads.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time
from typing import Any, Optional

import tfa

PPO_FLAGS = {  # flag → PpoConfig field (tfa train's names)
    "categories": "categories",
    "hidden": "hidden_width",
    "layers": "hidden_layers",
    "iterations": "iterations",
    "workers": "num_envs",
    "steps": "num_steps",
    "minibatch": "minibatch_size",
    "seed": "seed",
}


def parse_args(argv: Optional[list[str]] = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, type=pathlib.Path, help="run folder (new), e.g. runs/ray")
    p.add_argument("--actors", type=int, default=2, help="Ray rollout actors (default 2)")
    p.add_argument("--cpus-per-actor", type=int, default=1, help="CPUs (and environment threads) per actor")
    p.add_argument("--address", default=None, help="Ray cluster address (`auto`, `<head-ip>:6379`); default: start a local Ray")
    p.add_argument("--obs", default="complete", choices=["complete", "reduced", "augmented"], help="observation layout")
    p.add_argument("--env-config", type=pathlib.Path, help="environment file (configs/env.toml's format)")
    p.add_argument("--predictor", type=pathlib.Path, help="muscle predictor for --obs augmented")
    p.add_argument("--root", type=pathlib.Path, help="where the environment file's relative paths start")
    p.add_argument("--checkpoint-every", type=int, default=10, help="checkpoint interval in iterations (thesis 10)")
    for flag in PPO_FLAGS:
        p.add_argument(f"--{flag}", type=int, help=f"as `tfa train --{flag}`")
    return p.parse_args(argv)


def spec_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    as_str = lambda p: None if p is None else str(p.resolve())  # noqa: E731
    return {
        "obs": args.obs,
        "config": as_str(args.env_config),
        "predictor": as_str(args.predictor),
        "root": as_str(args.root),
    }


def make_actor_class(ray):
    @ray.remote
    class RolloutActor:
        """A share of the environments and a copy of the policy (tfa.Worker)."""

        def __init__(self, spec: dict[str, Any], ppo: str, worker: int, workers: int, threads: int) -> None:
            import tfa as tfa_in_actor

            self.worker = tfa_in_actor.Worker(tfa_in_actor.make_spec(**spec), ppo, worker, workers, threads)

        def collect(self) -> bytes:
            return self.worker.collect()

        def set_weights(self, weights: bytes) -> None:
            self.worker.set_weights(weights)

        def act(self, obs: list[float]) -> list[list[float]]:
            return self.worker.act(obs)

    return RolloutActor


def train(args: argparse.Namespace, log=print) -> list[dict[str, Optional[float]]]:
    """Runs the whole training; returns every iteration's metrics (metrics.csv's columns)."""
    import ray

    out: pathlib.Path = args.out
    held = [f for f in ("config.toml", "metrics.csv", "checkpoint.bin") if (out / f).exists()]
    if held:
        raise tfa.TfaError(f"--out {out}: already holds a run ({', '.join(held)}); choose another --out")
    overrides = {field: getattr(args, flag) for flag, field in PPO_FLAGS.items() if getattr(args, flag) is not None}
    ppo = tfa.ppo_config(overrides)
    spec = spec_kwargs(args)
    learner = tfa.Learner(tfa.make_spec(**spec), ppo, args.checkpoint_every)
    num_envs, total = learner.num_envs, learner.iterations
    for k in range(args.actors):
        tfa.share(num_envs, args.actors, k)  # refuses more actors than environments, naming both

    if not ray.is_initialized():
        ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    actor_class = make_actor_class(ray).options(num_cpus=args.cpus_per_actor)
    actors = [actor_class.remote(spec, ppo, k, args.actors, args.cpus_per_actor) for k in range(args.actors)]
    history = []
    started = time.perf_counter()
    for iteration in range(1, total + 1):
        waited_from = time.perf_counter()
        if iteration > 1:  # broadcast the weights of the last update (the first rollout uses the seed's)
            weights = ray.put(learner.weights())
            ray.get([a.set_weights.remote(weights) for a in actors])
        parts = ray.get([a.collect.remote() for a in actors])
        metrics = learner.learn(parts, time.perf_counter() - waited_from)
        every = args.checkpoint_every
        checkpoint = (every > 0 and iteration % every == 0) or iteration in (1, total)
        learner.save(out, checkpoint)
        history.append(metrics)
        ret = metrics["charts/episodic_return"]
        log(
            f"iteration {iteration}/{total} | {metrics['charts/SPS']:.0f} steps/s | return "
            f"{'-' if ret is None else f'{ret:.1f}'} | {time.perf_counter() - started:.1f} s"
        )
    for a in actors:
        ray.kill(a)
    return history


def main(argv: Optional[list[str]] = None) -> int:
    args = parse_args(argv)
    try:
        history = train(args)
    except tfa.TfaError as e:
        print(f"ray_ppo: error: {e}", file=sys.stderr)
        return 2
    seconds = sum(m["time/iteration_s"] or 0.0 for m in history)
    print(f"{args.out}: {len(history)} iterations, {len(history) / seconds:.3f} iterations/s (metrics.csv, checkpoint.bin, learning_curve.png)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
