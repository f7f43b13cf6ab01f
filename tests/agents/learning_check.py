"""The MRPL learning check on the ``sim`` suite, shared by the fast (CI) and slow tests.

Trains the residual recipe on the 40 training tasks with fixed seeds, then measures on the 20
held-out test tasks: MRPL's zero-trial success (z from the demonstration only), MRPL-NoDemo's
first trial (z from the prior) and HE-NG's success, all on the same number of episodes per task.
Run it by hand (it prints a progress log) with::

    PYTHONPATH=. python tests/agents/learning_check.py --iterations 60 --eval-every 10 [--tuned]

``--oracle`` runs the same check with the task encoder replaced by the true hole error
(``OracleLatents``): it measures what the residual SAC does once it is told the task, which
separates a shortfall of the RL from one of the task inference.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field

import numpy as np
import torch

import agents
from agents.interface import Agent
from benchmark.config import load_profile, method_config
from tasks import suites


def _profile_settings(method: str) -> dict[str, object]:
    """The ``default`` profile's resolved settings of ``method``, in float32 (the thresholds of the
    learning checks were measured in float32; pinned so that they hold on every CPU)."""
    return {**method_config(load_profile("default"), method), "amp_bf16": False}


FAST_MRPL: dict[str, object] = _profile_settings("mrpl")
"""The default profile's MRPL (2x256 actor and critics, 3x128 encoder, 5-D z, meta-batch 8 x 32, 250
updates and 500 env steps per iteration, reward scale 300, a learned entropy temperature with target
-3, gamma 0.9): the settings of the CI checks and of the reference run."""

TUNED_MRPL: dict[str, object] = {**FAST_MRPL, "batch_size": 256, "context_batch_size": 128}
"""The slow check's: the default profile's MRPL with 256 transitions (128 context) per task. With the
paper's fixed temperature of 1 at reward scale 100 the entropy bonus (up to 3 ln 2 a step) outweighs
the cost of a step spent on the rim (100 x 0.015 m), so the soft value prefers not to finish the
episode; at gamma 0.99 the critics overestimate the states just above full depth and the policy
learns to hover there: hence the profile's reward scale, temperature and gamma."""


@dataclass
class CheckResult:
    iterations: int
    updates: int
    env_steps: int
    wall_s: float
    success: dict[str, float]
    history: list[tuple[int, int, float]] = field(default_factory=list)


class OracleLatents:
    """Diagnostic: replace MRPL's task inference by the truth, to separate RL from task inference.

    Installed on one agent, it makes every posterior q(z | c) a point mass at the task's hole-position
    error (mm, in the first two latent dimensions, the rest zero): in the updates, in the
    posterior-z rollouts and in adaptation. ``blur`` adds U(-blur, blur) m per axis at every call
    (what a demonstration knows: the hole up to its own reset's state noise), and ``estimates``
    replaces the truth of given tasks (e.g. by the hole that a demonstration's last state implies).
    Prior draws stay prior draws. The task of a posterior call is the one whose B_c was sampled
    last (the agent samples B_c right before it infers z), or those set with ``use_tasks`` (for
    adaptation). If MRPL with oracle latents reaches the target and MRPL does not, the residual
    SAC can solve the tasks and the encoder is what falls short.
    """

    def __init__(self, agent: Agent, *task_suites: suites.Suite, blur: float = 0.0, seed: int = 0) -> None:
        self._agent = agent
        self._specs = {t: s.spec(t) for s in task_suites for t in s.task_ids}
        self._tasks: list[int] = []
        self.blur = blur
        self._rng = np.random.default_rng(seed)
        self.estimates: dict[int, tuple[float, float]] = {}
        sample = agent.context_buffer.sample

        def recording_sample(task_ids, n, rng):
            self.use_tasks(task_ids)
            return sample(task_ids, n, rng)

        agent.context_buffer.sample = recording_sample
        agent.learner.posterior = self.posterior

    def use_tasks(self, task_ids: list[int]) -> None:
        """The tasks, in order, of the next posterior call's batch."""
        self._tasks = [int(t) for t in task_ids]

    def posterior(self, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu = torch.zeros(len(self._tasks), self._agent.config.latent_size)
        for i, t in enumerate(self._tasks):
            hole = self.estimates.get(t, self._specs[t].hole_error)
            blur = self._rng.uniform(-self.blur, self.blur, size=2) if self.blur else 0.0
            mu[i, :2] = torch.tensor(np.asarray(hole) + blur, dtype=torch.float32) * 1000.0
        mu = mu[0] if context.dim() == 2 else mu
        return mu.to(context.device), torch.full_like(mu, 1e-8).to(context.device)


def critic_loss_given_latents(
    agent: Agent,
    oracle: OracleLatents,
    task_ids: list[int],
    *,
    shuffle: bool,
    batches: int = 20,
    meta_batch: int = 16,
    seed: int = 5,
) -> float:
    """Mean twin-Q loss of the agent's critics on its own replay, with every task's true latent or with
    the latents of the same tasks shuffled among the rows' tasks (the same batches for both calls).

    With oracle latents this is what the critic loss gains from knowing the task, the only signal
    that trains MRPL's encoder (eq. 4); the KL term it has to beat is beta * KL per task.
    """
    rng = np.random.default_rng(seed)
    values = []
    for _ in range(batches):
        tasks = [task_ids[i] for i in rng.integers(0, len(task_ids), meta_batch)]
        rl = torch.from_numpy(agent.rl_buffer.sample(tasks, agent.config.batch_size, rng))
        ctx = torch.from_numpy(agent.context_buffer.sample(tasks, agent.config.context_batch_size, rng))
        order = rng.permutation(meta_batch)
        oracle.use_tasks([tasks[i] for i in order] if shuffle else tasks)
        z_noise = torch.zeros(meta_batch, agent.config.latent_size)
        a_noise = torch.from_numpy(rng.standard_normal((meta_batch * agent.config.batch_size, 3))).float()
        with torch.no_grad():
            losses, _ = agent.learner.losses(rl, ctx, z_noise, a_noise)
        values.append(float(losses[0]))
    return float(np.mean(values))


def zero_trial_success(
    agent: Agent, suite: suites.Suite, episodes: int, seed: int, oracle: OracleLatents | None = None
) -> float:
    """Mean success of the first trial on every task of ``suite`` (``episodes`` resets each)."""
    sampler = suite.sampler(seed, threads=1)
    wins = []
    for task in suite.task_ids:
        if oracle is not None:
            oracle.use_tasks([task])
        demo = suite.demonstration(task) if agent.uses_demonstration else None
        policy = agent.adapter(task, demo).policy()
        wins += [t.succeeded for t in sampler.rollouts([task], policy, episodes)]
    return float(np.mean(wins))


def demo_posterior(agent: Agent, suite: suites.Suite) -> tuple[float, float, float]:
    """How much the demonstration's posterior q(z | demo) says about each task, over the suite's tasks.

    Returns (R^2 x, R^2 y, snr): the R^2 of a linear read-out of the task's hole error from the
    posterior mean (in-sample, latent_size + 1 coefficients; chance is about 0.3 on 20 tasks), and
    the spread of the posterior means across tasks over the mean posterior standard deviation.
    A decodable mean is not enough: a trial draws z = mu + sigma * eps, so with snr << 1 the z it
    acts on is mostly noise, and MRPL cannot beat MRPL-NoDemo (seen here: R^2 about 0.9 already at
    initialisation and after training, snr far below 1, posterior std close to the prior's).
    """
    means, stds, errors = [], [], []
    for task in suite.task_ids:
        context = agent.adapter(task, suite.demonstration(task)).context()
        with torch.no_grad():
            mu, var = agent.learner.posterior(context.to(agent.device))
        means.append(mu.cpu().numpy().reshape(-1))
        stds.append(var.sqrt().cpu().numpy().reshape(-1))
        errors.append(suite.spec(task).hole_error)
    means_arr = np.array(means)
    features = np.c_[means_arr, np.ones(len(means))]
    targets = np.array(errors)
    r2 = []
    for k in range(2):
        coef, *_ = np.linalg.lstsq(features, targets[:, k], rcond=None)
        r2.append(float(1 - np.var(targets[:, k] - features @ coef) / np.var(targets[:, k])))
    snr = float(means_arr.std(axis=0).mean() / np.array(stds).mean())
    return r2[0], r2[1], snr


def run(
    iterations: int,
    config: dict[str, object],
    *,
    seed: int = 0,
    suite_seed: int = 0,
    episodes: int = 1,
    eval_every: int = 0,
    log=None,
    save: str | None = None,
    oracle: bool = False,
    oracle_blur: float = 0.0,
) -> CheckResult:
    torch.set_num_threads(1)
    train = suites.load("sim", "train", suite_seed)
    test = suites.load("sim", "test", suite_seed)
    sampler = train.sampler(seed, threads=1)
    agent = agents.make("mrpl", seed=seed, **config)
    oracle_latents = OracleLatents(agent, train, test, blur=oracle_blur, seed=seed) if oracle else None
    start = time.perf_counter()
    history = []
    for it in range(iterations):
        stats = agent.train_iteration(sampler)
        if eval_every and ((it + 1) % eval_every == 0 or it + 1 == iterations):
            rate = zero_trial_success(agent, test, episodes, seed=1000, oracle=oracle_latents)
            history.append((it + 1, agent.updates, rate))
            # The same model acting with its mean action: how much of the success is sampling noise.
            mean_action = agents.make("mrpl", seed=seed, **{**config, "deterministic_adaptation": True})
            mean_action.load_state_dict(agent.state_dict())
            mean_oracle = OracleLatents(mean_action, train, test) if oracle else None
            rate_mean = zero_trial_success(mean_action, test, episodes, seed=1000, oracle=mean_oracle)
            r2x, r2y, snr = (float("nan"),) * 3 if oracle else demo_posterior(agent, test)
            if log:
                log(
                    f"it {it + 1} updates {agent.updates} env_steps {sampler.env_steps} "
                    f"wall {time.perf_counter() - start:.0f}s mrpl_zero_trial {rate:.2f} "
                    f"mean_action {rate_mean:.2f} demo_R2 {r2x:.2f}/{r2y:.2f} demo_snr {snr:.3f} "
                    f"qf {stats.get('qf_loss', float('nan')):.3f} kl {stats.get('kl', float('nan')):.2f} "
                    f"rollout_success {stats.get('rollout_success', float('nan')):.2f} "
                    f"alpha {stats.get('alpha', 1.0):.3f}"
                )
            if save:
                torch.save(agent.state_dict(), save)
    wall = time.perf_counter() - start
    nodemo = agents.make("mrpl-nodemo", seed=seed, **config)
    nodemo.load_state_dict(agent.state_dict())
    if oracle_latents is not None:
        oracle_latents.blur = 0.0
    success = {
        "mrpl": zero_trial_success(agent, test, episodes, seed=1000, oracle=oracle_latents),
        "mrpl-nodemo": zero_trial_success(nodemo, test, episodes, seed=1000),
        "he-ng": zero_trial_success(agents.make("he-ng"), test, episodes, seed=1000),
    }
    if oracle_latents is not None:
        # What one demonstration tells: the hole its last state implies (its own reset's noise in it).
        oracle_latents.estimates = {t: tuple(-test.demonstration(t).next_obs[-1][:2]) for t in test.task_ids}
        success["mrpl-oracle-demo-estimate"] = zero_trial_success(
            agent, test, episodes, seed=1000, oracle=oracle_latents
        )
        oracle_latents.estimates = {}
        if log:
            ids = list(train.task_ids)
            log(
                f"critic loss with the true task latents "
                f"{critic_loss_given_latents(agent, oracle_latents, ids, shuffle=False):.3f}, with shuffled "
                f"ones {critic_loss_given_latents(agent, oracle_latents, ids, shuffle=True):.3f}"
            )
    return CheckResult(iterations, agent.updates, sampler.env_steps, wall, success, history)


def compare_precisions(iterations: int, config: dict[str, object], seed: int = 0, log=print) -> dict:
    """The same training run in float32 and in bf16 autocast: per-iteration losses and rollout
    success, and the final zero-trial success of each (the bf16 learning-curve check)."""
    torch.set_num_threads(1)
    train, test = suites.load("sim", "train", 0), suites.load("sim", "test", 0)
    curves = {}
    for amp in (False, True):
        sampler = train.sampler(seed, threads=1)
        agent = agents.make("mrpl", seed=seed, **{**config, "amp_bf16": amp})
        start = time.perf_counter()
        rows = [agent.train_iteration(sampler) for _ in range(iterations)]
        wall = time.perf_counter() - start
        final = zero_trial_success(agent, test, 1, seed=1000)
        curves["bf16" if amp else "float32"] = (rows, final, wall)
    for it in range(iterations):
        cells = [
            f"{k}: qf {r[it]['qf_loss']:.2f} pi {r[it]['policy_loss']:.2f} "
            f"succ {r[it].get('rollout_success', float('nan')):.2f}"
            for k, (r, _, _) in curves.items()
        ]
        log(f"it {it + 1} | " + " | ".join(cells))
    for k, (_, final, wall) in curves.items():
        log(f"{k}: zero-trial success {final:.2f} after {iterations} iterations, train wall {wall:.0f}s")
    return curves


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--iterations", type=int, default=60)
    parser.add_argument("--eval-every", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--set", nargs="*", default=[], help="config overrides key=value (Python literals)")
    parser.add_argument("--compare-bf16", action="store_true", help="train in float32 and bf16, compare")
    parser.add_argument("--save", default=None, help="write the agent's state here at every evaluation")
    parser.add_argument(
        "--oracle",
        action="store_true",
        help="diagnostic: the true hole error as z in place of the encoder (OracleLatents)",
    )
    parser.add_argument(
        "--oracle-blur",
        type=float,
        default=0.0,
        help="with --oracle: train on the hole error + U(-b, b) m per axis",
    )
    parser.add_argument(
        "--tuned",
        action="store_true",
        help="start from TUNED_MRPL (256-transition batches), not FAST_MRPL (the default profile's)",
    )
    args = parser.parse_args()
    import ast

    base = TUNED_MRPL if args.tuned and not args.compare_bf16 else FAST_MRPL
    config = {**base, **{k: ast.literal_eval(v) for k, v in (kv.split("=", 1) for kv in args.set)}}
    print(f"config overrides: {config}", flush=True)
    if args.compare_bf16:
        compare_precisions(args.iterations, config, seed=args.seed, log=lambda s: print(s, flush=True))
        return
    result = run(
        args.iterations,
        config,
        seed=args.seed,
        episodes=args.episodes,
        eval_every=args.eval_every,
        log=lambda s: print(s, flush=True),
        save=args.save,
        oracle=args.oracle,
        oracle_blur=args.oracle_blur,
    )
    print(f"done: {result}", flush=True)


if __name__ == "__main__":
    main()
