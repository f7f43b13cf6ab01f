"""Adaptation sessions: Algorithm 2's protocol through the Adapter, seeded from the cell's ``CellSeeds``.

A session is one agent adapting to one task over a number of trials, each rolled out through the
session's own freshly seeded sampler, so no session depends on what ran before it. The cell's
adaptation and periodic evaluation and ``render`` all build their agents and sessions here, so a
rendered trial is the one the cell logged, and a privileged method is handed the task oracle in
one place only.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from benchmark.runner.seeds import CellSeeds
from tasks.runtime import DEFAULT_RUNTIME


def make_agent(
    method: str,
    seed: int,
    device: str,
    config: Any,
    state: dict[str, Any] | None,
    task_suites: Sequence[Any] = (),
):
    """A fresh agent of ``method``, with a trained model's state loaded into it when given.

    ``config`` is the method's config object as the grid built it (or None), or a dict of fields,
    as read back from a cell's config.json. A method registered as privileged is handed the task
    oracle of ``task_suites`` (the suites whose tasks it meets); any other method never sees it."""
    from agents import registry

    if isinstance(config, dict):
        agent = registry.make(method, seed=seed, device=device, **config)
    else:
        agent = registry.make(method, seed=seed, device=device, settings=config)
    if registry.info(method).privileged:
        oracles = [suite.oracle() for suite in task_suites]
        agent.attach_oracle(oracles[0].merged(*oracles[1:]))
    if state is not None:
        agent.load_state_dict(copy.deepcopy(state))
    return agent


def adaptation_agent(
    method: str,
    seeds: CellSeeds,
    session: int,
    device: str,
    config: Any,
    state: dict[str, Any] | None,
    suite,
):
    """The agent of session ``session`` of the cell whose seeds are ``seeds``, on ``suite``."""
    return make_agent(method, seeds.adaptation_agent(session), device, config, state, (suite,))


class Session:
    """One adaptation session of ``agent`` on ``task_id``, rolling out through a sampler seeded by ``seed``.

    The adapter reads the demonstration first if the method uses one; trial 0 is then the
    zero-trial, and each trial's trajectory is observed before the next one is rolled out.
    """

    def __init__(
        self, agent, suite, task_id: int, seed: int, demonstration, threads: int = DEFAULT_RUNTIME.sim_threads
    ):
        self.task_id = task_id
        self.seed = seed
        self.sampler = suite.sampler(seed, threads=threads)
        self.adapter = agent.adapter(task_id, demonstration if agent.uses_demonstration else None)

    def policy(self):
        """The policy of the next trial."""
        return self.adapter.policy()

    def trial(self) -> tuple[Any, int]:
        """Roll out the next trial and let the adapter observe it: (trajectory, adaptation env steps
        used so far, this trial included)."""
        trajectory = self.sampler.rollouts([self.task_id], self.adapter.policy(), 1)[0]
        self.adapter.observe(trajectory)
        return trajectory, int(self.sampler.env_steps)

    def run(self, trials: int) -> list[tuple[Any, int]]:
        """The next ``trials`` trials, as :meth:`trial` returns them."""
        return [self.trial() for _ in range(trials)]


def run_together(
    sessions: Sequence[Session], trials: int, on_trial: Callable[[int], None] | None = None
) -> list[list[tuple[Any, int]]]:
    """``[s.run(trials) for s in sessions]``, with each trial of every session stepped as one rollout.

    The sessions are independent (each has its own sampler, adapter and random streams), so
    rolling their trial k out together (``tasks.rollout.rollouts_together``) gives every session
    the trials it would get alone, bit for bit; a cell's 100 one-row sessions then pay the Python
    of a step once instead of 100 times. ``on_trial(k)`` is told before trial k starts."""
    from tasks.rollout import rollouts_together

    results: list[list[tuple[Any, int]]] = [[] for _ in sessions]
    for k in range(trials):
        if on_trial is not None:
            on_trial(k)
        requests = [(s.sampler, [s.task_id], s.adapter.policy(), 1) for s in sessions]
        for s, out, (trajectory,) in zip(sessions, results, rollouts_together(requests), strict=True):
            s.adapter.observe(trajectory)
            out.append((trajectory, int(s.sampler.env_steps)))
    return results


def zero_trials(agent, suite, draws: Sequence[tuple[int, int]], threads: int = 1) -> list:
    """The zero-trial trajectory of one session of ``agent`` per (task id, sampler seed) of ``draws``,
    in their order, all rolled out together (``run_together``): what the tools that compare methods
    at zero trial on the same resets measure."""
    sessions = [Session(agent, suite, task, seed, suite.demonstration(task), threads) for task, seed in draws]
    return [trials[0][0] for trials in run_together(sessions, 1)]


def adaptation_tasks(suite, test_tasks: int) -> list[int]:
    """The test tasks a cell adapts on: the first ``test_tasks`` of its suite's test split (the cell
    and the tools that re-run its sessions read them here)."""
    return list(suite.task_ids)[: int(test_tasks)]


def adaptation_session(
    agent,
    suite,
    task_id: int,
    seeds: CellSeeds,
    session: int,
    demonstration,
    threads: int = DEFAULT_RUNTIME.sim_threads,
) -> Session:
    """Session ``session`` of the cell whose seeds are ``seeds``, on ``task_id``."""
    return Session(agent, suite, task_id, seeds.adaptation_rollout(task_id, session), demonstration, threads)


def trial_rows(task_id: int, label: str, session: int, trial: int, env_steps: int, trajectory) -> list[tuple]:
    """The adapt.csv rows of one trial (return, success, insertion step, peak force)."""
    peak = trajectory.info.get("peak_force") if trajectory.info else None
    peak_force = float(np.max(peak)) if peak is not None and len(peak) else None
    metrics = (
        ("return", trajectory.episode_return),
        ("success", 1.0 if trajectory.succeeded else 0.0),
        ("insertion_step", trajectory.insertion_step),
        ("peak_force", peak_force),
    )
    return [
        (task_id, label, session, trial, env_steps, name, None if value is None else float(value))
        for name, value in metrics
    ]


def adaptation_rows(
    spec: Any, suite, trained_state: dict[str, Any] | None, on_trial: Callable[[int], None] | None = None
) -> list[tuple]:
    """The adapt.csv rows of a cell (a ``CellSpec``): ``run.sessions`` independent sessions on each
    of the suite's first ``run.test_tasks`` test tasks, run trial by trial as one rollout
    (:func:`run_together`; ``on_trial`` is told each trial's index as it starts)."""
    run = spec.run
    tasks = adaptation_tasks(suite, run.test_tasks)
    agents = [
        adaptation_agent(
            spec.cell.method, spec.seeds, session, run.device, spec.settings, trained_state, suite
        )
        for session in range(run.sessions)
    ]
    sessions = [
        adaptation_session(
            agent, suite, task_id, spec.seeds, session, suite.demonstration(task_id), run.sim_threads
        )
        for task_id in tasks
        for session, agent in enumerate(agents)
    ]
    results = iter(run_together(sessions, run.adapt_trials, on_trial))
    rows = []
    for task_id in tasks:
        label = suite.label(task_id)
        for session in range(run.sessions):
            for trial, (trajectory, steps) in enumerate(next(results)):
                rows += trial_rows(task_id, label, session, trial, steps, trajectory)
    return rows
