"""Stable-Baselines3's SAC, with its defaults, trained on one task through the gymnasium env.

An off-the-shelf agent no one here wrote, as a new user would run it: ``SAC("MlpPolicy", env,
seed=0, learning_starts=500)`` on ``sim`` train task 0, then its deterministic policy evaluated on
fresh resets. ``--scale`` picks the env's length units per metre (``tasks.gym_env``): in metres
(``--scale 1``) the state is a few thousandths, which a default MLP barely tells from zero; the
env's default scale is the one this agent learns in. From the checkout's root::

    pip install -e ".[sb3]" -c constraints.txt
    python -m examples.sb3_sac                          # 6,000 steps in the default scale
    python -m examples.sb3_sac --scale 1 100 --out sac.json   # metres, then centimetres

Prints one JSON line per scale (success rate, wall and CPU times) and, with ``--out``, writes them all.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from tasks import gym_env, suites

EVAL_SEED = 10_000
"""Evaluation episode i resets with seed ``EVAL_SEED + i``: resets training never drew (it starts at 0)."""


def _cpu() -> str:
    """The CPU's model name with its family and model numbers (Linux), for the record; the machine's
    architecture elsewhere."""
    try:
        fields = dict(
            line.split(":", 1) for line in Path("/proc/cpuinfo").read_text().splitlines() if ":" in line
        )
        fields = {k.strip(): v.strip() for k, v in fields.items()}
        return f"{fields['model name']} (cpu family {fields['cpu family']}, model {fields['model']})"
    except (OSError, KeyError):
        return platform.machine()


def success_rate(model: Any, env: Any, episodes: int) -> list[bool]:
    """Whether each of ``episodes`` deterministic episodes of ``model`` on ``env`` inserted the peg."""
    inserted = []
    for i in range(episodes):
        obs, info = env.reset(seed=EVAL_SEED + i)
        terminated = truncated = False
        while not (terminated or truncated):
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
        inserted.append(bool(info["success"]))
    return inserted


def train_and_evaluate(
    suite: str = "sim",
    split: str = "train",
    task_id: int = 0,
    steps: int = 6000,
    scale: float = gym_env.DEFAULT_SCALE,
    seed: int = 0,
    episodes: int = 10,
    learning_starts: int = 500,
    threads: int = 1,
) -> dict[str, Any]:
    """Train SAC for ``steps`` env steps on the task, evaluate ``episodes`` episodes; the record."""
    import stable_baselines3
    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(threads)
    env = gym_env.make(suite, split, task_id, scale=scale)
    start, start_cpu = time.perf_counter(), time.process_time()
    model = SAC("MlpPolicy", env, seed=seed, learning_starts=learning_starts)
    model.learn(total_timesteps=steps)
    trained, trained_cpu = time.perf_counter(), time.process_time()
    inserted = success_rate(model, gym_env.make(suite, split, task_id, scale=scale), episodes)
    return {
        "suite": suite,
        "split": split,
        "task_id": task_id,
        "scale": float(scale),
        "steps": steps,
        "learning_starts": learning_starts,
        "seed": seed,
        "episodes": episodes,
        "inserted": inserted,
        "success_rate": float(np.mean(inserted)),
        "train_seconds": round(trained - start, 1),
        "train_cpu_seconds": round(trained_cpu - start_cpu, 1),
        "evaluate_seconds": round(time.perf_counter() - trained, 1),
        "threads": threads,
        "cpu": _cpu(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m examples.sb3_sac", description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="sim", help="a suite of tasks.suites (default sim)")
    p.add_argument("--split", default="train", help="train or test (default train)")
    p.add_argument("--task", type=int, default=0, help="the task id (default 0)")
    p.add_argument("--steps", type=int, default=6000, help="training env steps (default 6000)")
    p.add_argument(
        "--scale",
        type=float,
        nargs="+",
        default=[gym_env.DEFAULT_SCALE],
        help=f"env length units per metre, one run each (default {gym_env.DEFAULT_SCALE:g})",
    )
    p.add_argument("--seed", type=int, default=0, help="SAC's seed (default 0)")
    p.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default 10)")
    p.add_argument("--learning-starts", type=int, default=500, help="SAC's learning_starts (default 500)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--out", type=Path, help="also write the records to this JSON file")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:  # bad input fails here, before any training
        counts = {"--steps": args.steps, "--episodes": args.episodes, "--threads": args.threads}
        for name, value in counts.items():
            if value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        if args.learning_starts < 0:
            raise ValueError(f"--learning-starts must be >= 0, got {args.learning_starts}")
        for scale in args.scale:
            gym_env.check_scale(scale)
        suites.load(args.suite, args.split).label(args.task)
        import stable_baselines3  # noqa: F401
    except ImportError:
        print('error: this example needs Stable-Baselines3: pip install -e ".[sb3]"', file=sys.stderr)
        return 2
    except (KeyError, ValueError) as e:
        print(f"error: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2
    records = []
    for scale in args.scale:
        record = train_and_evaluate(
            args.suite,
            args.split,
            args.task,
            args.steps,
            scale,
            args.seed,
            args.episodes,
            args.learning_starts,
            args.threads,
        )
        print(json.dumps(record), flush=True)
        records.append(record)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(records, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
