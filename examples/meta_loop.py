"""A meta-RL-style loop over the task API: meta-train on the train tasks, adapt to a test task from
its demonstration, with Stable-Baselines3's SAC as the learner.

The task's one demonstration is its context, as in context-based meta-RL: where the demonstration
ended is the inserted position in the task's state frame (it tells the hole-position error up to
the reset's own noise), and the policy sees the state relative to that point, and the point itself.

* Meta-training: SAC (its defaults) on the train env, a train task drawn at every reset with
  ``env.set_task``, the observation made with that task's context (``observe``).
* Adaptation on a test task: ``set_task`` to it, the policy conditioned on its demonstration,
  the demonstration's transitions added to the replay buffer, then ``--adapt-steps`` more SAC
  steps on the task; the success rate is measured before and after.

The default suite is ``sim-tasknoise``, whose state noise is drawn once per task, so that the
demonstration shows where the hole lies in every trial's state frame; on ``sim`` each reset draws
its own noise, and one demonstration tells the goal only to within +-2 mm per axis, more than the
clearance. From the checkout's root::

    pip install -e ".[sb3]" -c constraints.txt
    python -m examples.meta_loop --test-task 40

Prints one JSON line (success on the first train task, and on the test task before and after
adaptation; wall times) and, with ``--out``, writes it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from examples.sb3_sac import success_rate
from tasks.gym_env import DEFAULT_SCALE, check_scale
from tasks.meta_api import MetaBenchmark, Task, TaskSetEnv


def context_of(task: Task) -> np.ndarray:
    """The task's context for the policy: the last state of its demonstration (env units)."""
    return task.demonstration.next_obs[-1]


def observe(state: np.ndarray, context: np.ndarray) -> np.ndarray:
    """What the policy sees: the state relative to where the demonstration ended, and that point."""
    return np.concatenate([state - context, context])


class DemonstrationContext(gymnasium.Wrapper):
    """A task-set env that draws a task from ``tasks`` at every reset (``set_task``, from its own
    generator, reseeded with ``reset(seed=...)``) and shows the state with that task's context."""

    def __init__(self, env: TaskSetEnv, tasks: list[Task], seed: int = 0) -> None:
        super().__init__(env)
        self.tasks = list(tasks)
        self._rng = np.random.default_rng(seed)
        self._context = np.zeros(3)
        box = env.observation_space
        low = np.concatenate([box.low - box.high, box.low])  # a state minus a context, a context
        self.observation_space = gymnasium.spaces.Box(low, -low, dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        task = self.tasks[int(self._rng.integers(len(self.tasks)))]
        self.env.unwrapped.set_task(task)
        self._context = context_of(task)
        obs, info = self.env.reset(seed=seed, options=options)
        return observe(obs, self._context), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return observe(obs, self._context), reward, terminated, truncated, info


def add_demonstration(model: Any, task: Task) -> int:
    """Put the task's demonstration, with its context, into ``model``'s replay buffer; its length."""
    demo, context = task.demonstration, context_of(task)
    for t in range(len(demo)):
        last = t == len(demo) - 1
        model.replay_buffer.add(
            observe(demo.obs[t], context)[None],
            observe(demo.next_obs[t], context)[None],
            model.policy.scale_action(demo.actions[t])[None],
            np.array([demo.rewards[t]]),
            np.array([last and bool(demo.success[t])]),  # a terminal state only at the insertion
            [{"TimeLimit.truncated": last and not bool(demo.success[t])}],
        )
    return len(demo)


def meta_train_and_adapt(
    suite: str = "sim-tasknoise",
    test_task: int = 40,
    steps: int = 6000,
    adapt_steps: int = 1000,
    train_tasks: int | None = None,
    scale: float = DEFAULT_SCALE,
    seed: int = 0,
    episodes: int = 10,
    learning_starts: int = 500,
    threads: int = 1,
) -> dict[str, Any]:
    """The loop of the module docstring; the record of what it measured."""
    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(threads)
    bench = MetaBenchmark(suite, scale=scale)
    train = bench.train_tasks[:train_tasks]
    target = bench.task("test", test_task)
    start = time.perf_counter()
    meta_env = DemonstrationContext(bench.make_env("train"), train, seed)
    model = SAC("MlpPolicy", meta_env, seed=seed, learning_starts=learning_starts)
    model.learn(total_timesteps=steps)
    meta_trained = time.perf_counter()
    on_train = success_rate(model, DemonstrationContext(bench.make_env("train"), train[:1], seed), episodes)
    adapt_env = DemonstrationContext(bench.make_env("test"), [target], seed)
    before = success_rate(model, adapt_env, episodes)
    model.set_env(adapt_env)
    demo_rows = add_demonstration(model, target)
    model.learn(total_timesteps=adapt_steps, reset_num_timesteps=False)
    after = success_rate(model, adapt_env, episodes)
    return {
        "suite": suite,
        "train_suite": train[0].suite,
        "train_tasks": len(train),
        "test_task": test_task,
        "scale": bench.scale,
        "meta_train_steps": steps,
        "adapt_steps": adapt_steps,
        "demonstration_rows": demo_rows,
        "episodes": episodes,
        "success_on_the_first_train_task": float(np.mean(on_train)),
        "success_before_adaptation": float(np.mean(before)),
        "success_after_adaptation": float(np.mean(after)),
        "meta_train_seconds": round(meta_trained - start, 1),
        "adapt_seconds": round(time.perf_counter() - meta_trained, 1),
    }


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m examples.meta_loop", description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="sim-tasknoise", help="the benchmark's suite (default sim-tasknoise)")
    p.add_argument("--test-task", type=int, default=40, help="the test task to adapt to (default 40)")
    p.add_argument("--steps", type=int, default=6000, help="meta-training env steps (default 6000)")
    p.add_argument("--adapt-steps", type=int, default=1000, help="adaptation env steps (default 1000)")
    p.add_argument("--train-tasks", type=int, help="meta-train on the first N train tasks (default all)")
    p.add_argument("--scale", type=float, default=DEFAULT_SCALE, help="env length units per metre")
    p.add_argument("--seed", type=int, default=0, help="SAC's and the task draws' seed (default 0)")
    p.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default 10)")
    p.add_argument("--learning-starts", type=int, default=500, help="SAC's learning_starts (default 500)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--out", type=Path, help="also write the record to this JSON file")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:  # bad input fails here, before any training
        counts = {"--steps": args.steps, "--episodes": args.episodes, "--threads": args.threads}
        counts.update({"--train-tasks": args.train_tasks} if args.train_tasks is not None else {})
        for name, value in counts.items():
            if value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        for name, value in (("--adapt-steps", args.adapt_steps), ("--learning-starts", args.learning_starts)):
            if value < 0:
                raise ValueError(f"{name} must be >= 0, got {value}")
        check_scale(args.scale)
        MetaBenchmark(args.suite, scale=args.scale).task("test", args.test_task)
        import stable_baselines3  # noqa: F401
    except ImportError:
        print('error: this example needs Stable-Baselines3: pip install -e ".[sb3]"', file=sys.stderr)
        return 2
    except (KeyError, ValueError) as e:
        print(f"error: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2
    record = meta_train_and_adapt(
        args.suite,
        args.test_task,
        args.steps,
        args.adapt_steps,
        args.train_tasks,
        args.scale,
        args.seed,
        args.episodes,
        args.learning_starts,
        args.threads,
    )
    print(json.dumps(record), flush=True)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
