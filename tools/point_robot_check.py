"""The outside check of issue 22: the project's PEARL learner on oyster's point robot.

``python -m tools.point_robot_check [--out results/point_robot] [--iterations N] [--updates U]
[--batch B] [--eval-every E] [--seed S] [--told-goal]``

It trains ``agents.mrpl.MRPLAgent`` (variant ``pearl``: no residual, no demonstration) on the 80
training goals of ``tasks.point_robot`` with oyster's settings (``configs/point-robot.json``),
except for what a shared 2-core CPU cannot afford (the options above; the defaults are what the
shipped result used), and evaluates it as oyster does: per test goal a first trajectory with a
prior z, then z from the posterior of all trajectories so far, deterministic actions, three
trajectories, the score being the last one's return. Beside it, for the same goals and starts,
the goal-aware optimum and the move-to-the-centre return (``tasks.point_robot.greedy_return``);
and how well the posterior mean after the first trajectory tells the goal (R^2 on the test goals
of a linear read-out fitted on the training goals' posterior means).

It writes ``curve.csv`` (one row per evaluation), ``summary.json`` and ``curve.png`` into
``--out``. The check passes when the last-trajectory return is at least halfway from the
goal-agnostic return to the optimum and R^2 >= 0.8. Returns are in oyster's units.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from agents import catalogue, registry
from agents.mrpl import MRPLAgent, MRPLConfig, TCRPPolicy
from agents.mrpl_learner import ToldLatents
from agents.variants import MRPLVariant
from benchmark import store
from tasks import point_robot as pr

PEARL = catalogue.only(
    lambda r: r.role == "method" and not r.uses_demonstration and isinstance(r.variant, MRPLVariant)
)
"""PEARL: the learned method of MRPL's class that reads no demonstration (the check's learner)."""
OYSTER_REWARD_SCALE = 100.0
"""oyster's ``reward_scale`` for the point robot, per oyster unit of reward."""
TRIALS = 3
"""Evaluation trajectories per test goal (oyster: 60 steps, horizon 20)."""
HALFWAY = 0.5
"""Pass: the last-trajectory return at least this far from the goal-agnostic return to the optimum."""
R2_FLOOR = 0.8
"""Pass: R^2 of the goal read out of the posterior mean after the first trajectory."""
_TRAIN_STREAM, _EVAL_STREAM = 1, 2


@dataclass(frozen=True)
class CheckConfig:
    """What the CPU forces to shrink (oyster: 500 iterations of 1,000 updates at 16 x 256)."""

    iterations: int = 45
    """Training iterations (each: 5 sampled tasks x (200 prior + 200 posterior) env steps)."""
    updates: int = 200
    """Gradient updates per iteration."""
    batch: int = 64
    """Transitions per task in each update's meta-batch (of 16 tasks)."""
    eval_every: int = 5
    """Iterations between evaluations (one also before training)."""
    seed: int = 0
    """Seed of the agent (networks, sampling) and of the training and evaluation starts."""
    told_goal: bool = False
    """The control: the same learner told each task's goal as z (``ToldGoalAgent``), so that a
    failure of the check can be laid on the encoder path or on the RL at this budget."""

    def __post_init__(self) -> None:
        for name in ("iterations", "updates", "batch", "eval_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"point robot check: --{name.replace('_', '-')} must be >= 1")


def agent_config(check: CheckConfig) -> MRPLConfig:
    """oyster's point-robot settings in the project's units (``tasks.point_robot.UNIT`` m per unit);
    the told-goal control's z is the 2-D goal itself."""
    return MRPLConfig(
        latent_size=2 if check.told_goal else 5,
        policy_hidden=(300, 300, 300),
        critic_hidden=(300, 300, 300),
        encoder_hidden=(200, 200, 200),
        lr=3e-4,
        gamma=0.99,
        reward_scale=OYSTER_REWARD_SCALE / pr.UNIT,
        kl_weight=0.1,
        batch_size=check.batch,
        context_batch_size=64,
        meta_batch=16,
        horizon=pr.HORIZON,
        num_initial_steps=200,
        num_tasks_sample=5,
        num_steps_prior=200,
        num_steps_posterior=0,
        num_extra_rl_steps_posterior=200,
        num_train_steps_per_itr=check.updates,
        obs_scale=1.0 / pr.UNIT,
        target_entropy=None,
        amp_bf16=False,
        deterministic_adaptation=True,
        num_exploration_trials=1,
    )


class ToldGoalAgent(MRPLAgent):
    """The control of the check: PEARL's learner with every z told, the task's goal (oyster units).

    Collection and every update use the goal as z (``ToldLatents``: the actor and critics see it,
    and the encoder, cut from the critic, regresses it from the context instead), so what is left
    to learn is goal-conditioned SAC at the check's budget. Its evaluation tells z too.
    """

    def __init__(self, config: MRPLConfig, goals: np.ndarray, seed: int) -> None:
        pearl = registry.info(PEARL)
        super().__init__(config, variant=pearl.variant, seed=seed)
        self.name, self.recipe, self.uses_demonstration = pearl.name, pearl.recipe, pearl.uses_demonstration
        self.goals = torch.as_tensor(np.asarray(goals), dtype=torch.float32)

    def _collect(self, sampler, task_ids, num_steps, posterior, to_context) -> None:
        super()._collect(sampler, task_ids, num_steps, True, to_context)

    def _posterior_latents(self, task_ids) -> dict[int, torch.Tensor]:
        return {int(t): self.goals[int(t)] for t in task_ids}

    def _update(self, batch_tasks: list[int]) -> dict[str, torch.Tensor]:
        cfg = self.config
        rl = torch.from_numpy(self.rl_buffer.sample(batch_tasks, cfg.batch_size, self._rng))
        ctx = torch.from_numpy(self.context_buffer.sample(batch_tasks, cfg.context_batch_size, self._rng))
        z = self.goals[batch_tasks]
        told = ToldLatents(latents=z, targets=z, mask=torch.ones(ctx.shape[:2]))
        return self.learner.update(rl, ctx, self._generator, told)

    def told_policy(self, task: int) -> TCRPPolicy:
        """Deterministic actions with z the task's goal (the control's evaluation)."""
        return TCRPPolicy(self, {int(task): self.goals[int(task)]}, torch.Generator(), deterministic=True)


def readout_r2(
    train_mu: np.ndarray, train_goals: np.ndarray, test_mu: np.ndarray, test_goals: np.ndarray
) -> float:
    """R^2 on the test goals of the least-squares affine map mu -> goal fitted on the training goals.

    Pooled over both coordinates, against the test goals' own mean (out-of-sample R^2)."""
    design = np.column_stack([train_mu, np.ones(len(train_mu))])
    weights, *_ = np.linalg.lstsq(design, train_goals, rcond=None)
    predicted = np.column_stack([test_mu, np.ones(len(test_mu))]) @ weights
    residual = np.sum((test_goals - predicted) ** 2)
    spread = np.sum((test_goals - test_goals.mean(axis=0)) ** 2)
    return float(1.0 - residual / spread)


def evaluate(agent: MRPLAgent, goals: np.ndarray, seed: int) -> dict[str, float]:
    """oyster's evaluation on the test goals, the bounds for the same starts, and the read-out R^2.

    The starts come from a generator seeded by ``seed`` alone, so every evaluation of a run sees
    the same starts. Training goals get only the first (prior-z) trajectory, for the read-out.
    """
    sampler = pr.PointRobotSampler(
        goals, range(len(goals)), np.random.default_rng(np.random.SeedSequence([seed, _EVAL_STREAM]))
    )

    told = isinstance(agent, ToldGoalAgent)

    def next_policy(adapter, task: int):
        return agent.told_policy(task) if told else adapter.policy()

    def first_posterior_mean(task: int):
        adapter = agent.adapter(task, None)
        trial = sampler.rollouts([task], next_policy(adapter, task))[0]
        adapter.observe(trial)
        with torch.no_grad():
            mu, _ = agent.learner.posterior(adapter.context().to(agent.device))
        return adapter, trial, mu.cpu().double().numpy()

    returns, starts, test_mu = [], [], []
    for task in pr.TEST_IDS:
        adapter, trial, mu = first_posterior_mean(task)
        trials = [trial]
        for _ in range(TRIALS - 1):
            trials.append(sampler.rollouts([task], next_policy(adapter, task))[0])
            adapter.observe(trials[-1])
        returns.append([pr.oyster_return(t) for t in trials])
        starts.append(pr.oyster_states(trials[-1])[0])
        test_mu.append(mu)
    train_mu = [first_posterior_mean(task)[2] for task in pr.TRAIN_IDS]
    test_goals, starts = goals[list(pr.TEST_IDS)], np.array(starts)
    returns = np.array(returns)
    aware = pr.greedy_return(starts, test_goals, test_goals).mean()
    agnostic = pr.greedy_return(starts, np.zeros_like(test_goals), test_goals).mean()
    last = returns[:, -1].mean()
    return {
        "first_return": float(returns[:, 0].mean()),
        "last_return": float(last),
        "goal_aware": float(aware),
        "goal_agnostic": float(agnostic),
        "progress": float((last - agnostic) / (aware - agnostic)),
        "r2": readout_r2(np.array(train_mu), goals[list(pr.TRAIN_IDS)], np.array(test_mu), test_goals),
    }


def passes(row: dict[str, float]) -> bool:
    """The issue's bar: halfway from goal-agnostic to goal-aware, and R^2 >= 0.8."""
    return row["progress"] >= HALFWAY and row["r2"] >= R2_FLOOR


FIELDS = (
    "iteration",
    "env_steps",
    "updates",
    "last_return",
    "first_return",
    "r2",
    "goal_aware",
    "goal_agnostic",
    "progress",
    "kl",
    "qf_loss",
    "wall_s",
)


def train_and_evaluate(check: CheckConfig, log=print, on_row=None) -> list[dict[str, float]]:
    """Train for ``check.iterations`` iterations; one evaluation row every ``eval_every`` of them.

    ``on_row(rows)`` is called after each evaluation with the rows so far (to write them as they
    come: a run stopped early leaves the same rows as a shorter run would)."""
    goals = pr.draw_goals()
    config = agent_config(check)
    if check.told_goal:
        agent: MRPLAgent = ToldGoalAgent(config, goals, check.seed)
    else:
        agent = registry.make(PEARL, seed=check.seed, settings=config)
    train_rng = np.random.default_rng(np.random.SeedSequence([check.seed, _TRAIN_STREAM]))
    sampler = pr.PointRobotSampler(goals, pr.TRAIN_IDS, train_rng)
    rows: list[dict[str, float]] = []
    stats: dict[str, float] = {}
    start = time.perf_counter()
    for iteration in range(check.iterations + 1):
        if iteration:
            stats = agent.train_iteration(sampler)
        if iteration % check.eval_every == 0 or iteration == check.iterations:
            row = {
                "iteration": iteration,
                "env_steps": sampler.env_steps,
                "updates": agent.updates,
                **evaluate(agent, goals, check.seed),
                "kl": stats.get("kl", float("nan")),
                "qf_loss": stats.get("qf_loss", float("nan")),
                "wall_s": round(time.perf_counter() - start, 1),
            }
            rows.append(row)
            if on_row is not None:
                on_row(rows)
            log(
                f"it {iteration:4d}  updates {agent.updates:6d}  steps {sampler.env_steps:7d}  "
                f"last {row['last_return']:7.2f} (agnostic {row['goal_agnostic']:.2f}, aware "
                f"{row['goal_aware']:.2f}, progress {row['progress']:.2f})  R2 {row['r2']:.3f}  "
                f"{row['wall_s']:.0f} s"
            )
    return rows


def write_results(rows: list[dict[str, float]], check: CheckConfig, out: Path) -> dict:
    """curve.csv, summary.json and curve.png (each written atomically: ``store.write_atomic``)."""
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=FIELDS)
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{row[k]:.6g}" if isinstance(row[k], float) else row[k]) for k in FIELDS})
    store.write_atomic(out / "curve.csv", text.getvalue().encode())
    final = rows[-1]
    first_pass = next((r for r in rows if passes(r)), None)
    summary = {
        "check": asdict(check),
        "agent_config": asdict(agent_config(check)),
        "final": final,
        "complete": final["iteration"] == check.iterations,
        "passes": passes(final),
        "first_passing_iteration": None if first_pass is None else first_pass["iteration"],
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "machine": platform.processor() or platform.machine(),
    }
    store.write_atomic(out / "summary.json", (json.dumps(summary, indent=2) + "\n").encode())
    figure(rows, out / "curve.png")
    return summary


def figure(rows: list[dict[str, float]], path: Path) -> None:
    """Last-trajectory return with both bounds and the halfway line; R^2 with its floor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import seaborn as sns

    sns.set_theme(style="whitegrid", context="paper")
    steps = np.array([r["env_steps"] for r in rows]) / 1e3
    col = {
        k: np.array([r[k] for r in rows])
        for k in ("last_return", "first_return", "goal_aware", "goal_agnostic", "r2")
    }
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.4))
    sns.lineplot(
        x=steps, y=col["last_return"], ax=left, marker="o", label="PEARL, 3rd trajectory (posterior z)"
    )
    sns.lineplot(x=steps, y=col["first_return"], ax=left, marker=".", label="PEARL, 1st trajectory (prior z)")
    left.plot(steps, col["goal_aware"], "k--", label="goal-aware optimum")
    left.plot(steps, col["goal_agnostic"], "k:", label="move to the centre")
    left.plot(
        steps, (col["goal_aware"] + col["goal_agnostic"]) / 2, color="grey", lw=0.8, label="halfway (pass)"
    )
    left.set(xlabel="env steps (thousands)", ylabel="return, 20 test goals (mean)", title="Point robot")
    left.legend(fontsize=7)
    sns.lineplot(x=steps, y=col["r2"], ax=right, marker="o", label="goal from posterior mean")
    right.axhline(R2_FLOOR, color="grey", lw=0.8, label="pass")
    right.set(
        xlabel="env steps (thousands)",
        ylabel="R$^2$ on test goals",
        ylim=(min(-0.1, col["r2"].min() - 0.05), 1.02),
    )
    right.set_title("Encoder after the first trajectory")
    right.legend(fontsize=7)
    fig.tight_layout()
    picture = io.BytesIO()
    fig.savefig(picture, format="png", dpi=150)
    plt.close(fig)
    store.write_atomic(path, picture.getvalue())


def main(argv: list[str] | None = None) -> int:
    defaults = CheckConfig()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/point_robot"))
    parser.add_argument("--iterations", type=int, default=defaults.iterations)
    parser.add_argument("--updates", type=int, default=defaults.updates)
    parser.add_argument("--batch", type=int, default=defaults.batch)
    parser.add_argument("--eval-every", type=int, default=defaults.eval_every)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument(
        "--told-goal", action="store_true", help="the control: z told, the goal itself (ToldGoalAgent)"
    )
    args = parser.parse_args(argv)
    try:
        check = CheckConfig(
            args.iterations, args.updates, args.batch, args.eval_every, args.seed, args.told_goal
        )
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS", "1")))
    rows = train_and_evaluate(
        check,
        log=lambda line: print(line, flush=True),
        on_row=lambda rows: write_results(rows, check, args.out),
    )
    summary = write_results(rows, check, args.out)
    print(json.dumps({"passes": summary["passes"], **summary["final"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
