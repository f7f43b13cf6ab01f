"""How much a task encoder (TEN) knows about the task, measured during training (train.csv rows).

"The encoder learns no task" should be a curve anyone can regenerate, not an inference from
success rates. At each periodic evaluation of a recipe whose agent has a TEN (the MRPL family,
PEARL, MRPL-Privileged), this module reads the posterior q(z | c) of every task with c = the
task's demonstration (preprocessed as the method's adapter preprocesses it) and logs:

* ``encoder_r2``: R^2 on the test tasks of a linear read-out of the posterior mean, fitted by least
  squares on the training tasks, predicting the task's true 2-D goal offset (pooled over x and y:
  1 - SS_res / SS_tot, SS_tot around the test tasks' mean). 1 is a perfect read-out; 0 or below
  means the mean carries no linearly readable goal.
* ``encoder_error_mm``: the read-out's mean horizontal error on the test tasks (mm), and beside it
  ``demo_error_mm``: the error of what the demonstration's last state reveals (HE-DG's aim), the
  bar an encoder must reach to beat simply reading the demonstration.
* ``encoder_kl``: the mean KL(q(z | demo) || N(0, I)) on the test tasks, and ``encoder_std``: the
  posterior's mean standard deviation (over tasks and latent dimensions).

The true offsets come from the suites' ``TaskOracle``. It is used here, in the benchmark's logging,
only: the agent is never handed it, so a method that is not privileged stays so. The rows have an
empty task column (they summarise all test tasks) and the recipe's name in the method column.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from tasks.controllers import demonstration_goal

METRICS = ("encoder_r2", "encoder_error_mm", "demo_error_mm", "encoder_kl", "encoder_std")
"""The train.csv metrics this module writes, in the order it writes them."""
MM = 1000.0


def has_encoder(agent: Any) -> bool:
    """Whether ``agent`` infers z with a TEN posterior (an MRPL-family or privileged learner)."""
    return callable(getattr(getattr(agent, "learner", None), "posterior", None))


def posteriors(agent: Any, suite: Any, task_ids: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """(mu, var), each (tasks, latent): q(z | the task's demonstration), as the adapter would read it."""
    import torch

    from agents.mrpl import transition_rows

    mus, variances = [], []
    for task in task_ids:
        rows = transition_rows(suite.demonstration(task), agent.variant.residual)
        context = agent.scales.context(torch.as_tensor(rows, dtype=torch.float32)).to(agent.device)
        with torch.no_grad():
            mu, var = agent.learner.posterior(context)
        mus.append(mu.float().cpu().numpy())
        variances.append(var.float().cpu().numpy())
    return np.array(mus, dtype=float), np.array(variances, dtype=float)


def linear_readout(features: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Least-squares weights (features + 1, targets) of an affine read-out (the minimum-norm solution
    where the training tasks are fewer than the features)."""
    design = np.column_stack([features, np.ones(len(features))])
    weights, *_ = np.linalg.lstsq(design, targets, rcond=None)
    return weights


def predict(weights: np.ndarray, features: np.ndarray) -> np.ndarray:
    return np.column_stack([features, np.ones(len(features))]) @ weights


def r_squared(truth: np.ndarray, predicted: np.ndarray) -> float:
    """1 - SS_res / SS_tot pooled over the target's columns (NaN when the truth does not vary)."""
    total = float(((truth - truth.mean(axis=0)) ** 2).sum())
    if total == 0.0:
        return float("nan")
    return 1.0 - float(((truth - predicted) ** 2).sum()) / total


def encoder_information(
    agent: Any,
    train_suite: Any,
    train_ids: Sequence[int],
    test_suite: Any,
    test_ids: Sequence[int],
) -> dict[str, float]:
    """The five measures of the module docstring for ``agent``'s TEN (metric name -> value)."""
    train_oracle, test_oracle = train_suite.oracle(), test_suite.oracle()
    train_mu, _ = posteriors(agent, train_suite, train_ids)
    test_mu, test_var = posteriors(agent, test_suite, test_ids)
    train_truth = np.array([train_oracle.goal_offset(t) for t in train_ids])
    test_truth = np.array([test_oracle.goal_offset(t) for t in test_ids])
    predicted = predict(linear_readout(train_mu, train_truth), test_mu)
    # The goal in the state frame lies at -goal_offset: the demonstration's last state reveals it.
    revealed = np.array([-demonstration_goal(test_suite.demonstration(t))[:2] for t in test_ids])
    kl = 0.5 * (test_var + test_mu**2 - 1.0 - np.log(test_var)).sum(axis=1)
    return {
        "encoder_r2": r_squared(test_truth, predicted),
        "encoder_error_mm": float(np.linalg.norm(predicted - test_truth, axis=1).mean() * MM),
        "demo_error_mm": float(np.linalg.norm(revealed - test_truth, axis=1).mean() * MM),
        "encoder_kl": float(kl.mean()),
        "encoder_std": float(np.sqrt(test_var).mean()),
    }


def encoder_rows(
    agent: Any,
    recipe: str,
    iteration: int,
    env_steps: int,
    train_suite: Any,
    train_ids: Sequence[int],
    test_suite: Any,
    test_ids: Sequence[int],
) -> list[tuple]:
    """train.csv rows (iteration, env_steps, recipe, None, metric, value); none without a TEN, nor
    on a suite whose oracle cannot tell the true goal offsets (read here, in the logging only: the
    agent is not handed them)."""
    from tasks import suites

    if not has_encoder(agent) or not suites.info(train_suite.name).knows_tasks:
        return []
    measured = encoder_information(agent, train_suite, train_ids, test_suite, test_ids)
    return [(iteration, env_steps, recipe, None, name, measured[name]) for name in METRICS]
