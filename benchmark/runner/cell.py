"""One cell of the grid: train its recipe (resumably), evaluate it on the way, adapt, write the logs.

A cell is idempotent: run twice, it does its work once. It can run in any process (the backends
pickle a :class:`CellSpec`), so everything it needs is in the spec and everything it produces is in
its folder. The seeds of every draw come from the cell's identity (``benchmark.runner.seeds``), and each
adaptation session rolls out through its own freshly seeded sampler, so no result depends on
which process ran the cell, on what ran before it, or on whether it was interrupted.

Recipe owners (``mrpl``, ``mrpl-noresi``, ``maml``, ...) train on the training tasks of a suite that
trains (``sim``, ``sim-tasknoise``) for ``iterations`` iterations of Algorithm 1, evaluate every
method that shares the recipe every ``eval_every`` iterations, and checkpoint every
``checkpoint_every``; a killed run restarts from the newest good checkpoint, whose training rows
travel inside it. Every other method loads the final checkpoint of its owner's cell on the suite
that trains its models, and ``pegs14`` cells load the ``sim`` model without further training (as
the paper deploys its simulated policy). Privileged methods (``agents.registry``) are handed the
suites' ``TaskOracle``; no other method ever is.

What a cell is lives in ``benchmark.runner.cellspec``, its adaptation sessions and their seeds in
``benchmark.runner.sessions``, its manifest in ``benchmark.runner.manifest``; this module orchestrates them.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmark import store
from benchmark.runner import encoder_info
from benchmark.runner.cellspec import CellSpec
from benchmark.runner.manifest import manifest
from benchmark.runner.sessions import Session, adaptation_rows, make_agent, run_together
from benchmark.runner.torch_first import load_torch_before_mujoco
from benchmark.runner.user_modules import import_modules
from benchmark.store import CHECKPOINT_KEYS


class CellRunner:
    """Runs one :class:`CellSpec`; ``report`` receives one-line notices (recovered corruption)."""

    def __init__(self, spec: CellSpec, report: Callable[[str], None] | None = None):
        self.spec = spec
        self.run = spec.run
        self.folder = spec.folder
        self.profile_dir = Path(spec.profile_dir)
        self.report = report or (lambda message: None)
        self.started = time.time()
        self.resumed_from: int | None = None
        self.phase_note: dict[str, Any] = {}

    # -- progress ------------------------------------------------------------------------------

    def progress(self, **fields: Any) -> None:
        self.phase_note.update(fields)
        store.write_progress(
            self.profile_dir,
            self.spec.cell,
            state="running",
            host=socket.gethostname(),
            pid=os.getpid(),
            started=self.started,
            **self.phase_note,
        )

    def write(self, name: str, data: bytes) -> None:
        store.write_atomic(self.folder / name, data)

    # -- main ----------------------------------------------------------------------------------

    def prepare(self) -> bool:
        """Whether the cell is still to compute: a finished cell is left alone, a stale unfinished
        one removed, a corrupt or partial one cleared (its checkpoints kept) with a notice."""
        spec = self.spec
        state = store.inspect_cell(self.folder)
        if state.state == "done":
            return False
        if store.check_config(self.folder, spec.config, spec.cell, replace=self.report):
            state = store.inspect_cell(self.folder)  # a stale unfinished cell was removed: afresh
        if state.state in ("corrupt", "partial"):
            start = (
                "the start"
                if state.checkpoint_iteration is None
                else f"its last good checkpoint (at most iteration {state.checkpoint_iteration})"
            )
            self.report(f"cell {spec.cell}: {state.reason}; recomputing from {start}")
            store.clear_results(self.folder)
        return True

    def execute(self) -> Path:
        import torch

        torch.set_num_threads(self.run.torch_threads)
        if not self.prepare():
            return self.folder
        spec = self.spec
        self.progress(phase="starting")
        self.write(store.CONFIG, store.canonical_json(spec.config))

        from tasks import suites

        trained_state = None
        files = [store.CONFIG]
        if spec.trains:
            train_rows, trained_state = self.train(suites)
            self.write(store.TRAIN_CSV, store.csv_bytes(store.TRAIN_COLUMNS, train_rows))
            # the final checkpoint is the trained model other cells load: guarded by the marker too
            final = store.checkpoint_path(self.folder, self.run.iterations)
            files += [store.TRAIN_CSV, str(final.relative_to(self.folder))]
        elif spec.owner is not None:
            trained_state = store.load_trained_state(
                self.profile_dir, spec.owner, self.run.iterations, f"cell {spec.cell}"
            )
        adapt_rows = self.adapt(suites, trained_state)
        self.write(store.ADAPT_CSV, store.csv_bytes(store.ADAPT_COLUMNS, adapt_rows))
        files.append(store.ADAPT_CSV)
        self.write(store.MANIFEST, store.canonical_json(manifest(spec, self.started, self.resumed_from)))
        store.mark_done(self.folder, files)
        store.clear_progress(self.profile_dir, spec.cell)
        return self.folder

    # -- training ------------------------------------------------------------------------------

    def train(self, suites) -> tuple[list[tuple], dict[str, Any]]:
        """Algorithm 1 for ``iterations`` iterations, resuming from the newest good checkpoint."""
        spec, run = self.spec, self.run
        seeds = spec.seeds
        seed = seeds.training
        train_suite = suites.load(spec.cell.suite, "train", run.task_seed)
        test_suite = suites.load(spec.cell.suite, "test", run.task_seed)
        agent = make_agent(spec.cell.method, seed, run.device, spec.settings, None, (train_suite, test_suite))
        sampler = train_suite.sampler(seeds.training_sampler(), threads=run.sim_threads)
        if run.train_tasks > len(sampler.task_ids):
            raise ValueError(
                f"run.train_tasks={run.train_tasks}, but {spec.cell.suite} has only "
                f"{len(sampler.task_ids)} training tasks"
            )
        sampler.task_ids = list(sampler.task_ids)[: run.train_tasks]
        resumed = self.resume(agent, sampler)
        if resumed is not None:
            start, rows = resumed
        else:
            start = 0
            rows = self.evaluate(agent, test_suite, 0, int(sampler.env_steps))
            rows += self.encoder_information(agent, train_suite, sampler.task_ids, test_suite, 0, 0)
        for iteration in range(start + 1, run.iterations + 1):
            self.progress(
                phase="train",
                iteration=iteration,
                iterations=run.iterations,
                env_steps=int(sampler.env_steps),
            )
            diagnostics = agent.train_iteration(sampler)
            env_steps = int(sampler.env_steps)
            for name in sorted(diagnostics):
                rows.append((iteration, env_steps, spec.recipe, None, name, float(diagnostics[name])))
            if iteration % run.eval_every == 0 or iteration == run.iterations:
                rows += self.evaluate(agent, test_suite, iteration, env_steps)
                rows += self.encoder_information(
                    agent, train_suite, sampler.task_ids, test_suite, iteration, env_steps
                )
            if iteration % run.checkpoint_every == 0 or iteration == run.iterations:
                store.save_checkpoint(
                    self.folder,
                    iteration,
                    {
                        "iteration": iteration,
                        "env_steps": env_steps,
                        "agent": agent.state_dict(),
                        "sampler": sampler.state_dict(),
                        "rows": [list(r) for r in rows],
                    },
                )
        return rows, agent.state_dict()

    def resume(self, agent, sampler) -> tuple[int, list[tuple]] | None:
        """Agent and sampler restored from the newest good checkpoint: its iteration and the training
        rows so far (None when there is none)."""
        checkpoint = store.load_latest_checkpoint(self.folder, CHECKPOINT_KEYS, self.report)
        if checkpoint is None:
            return None
        agent.load_state_dict(checkpoint["agent"])
        sampler.load_state_dict(checkpoint["sampler"])
        start = int(checkpoint["iteration"])
        self.resumed_from = start
        if start > self.run.iterations:
            raise store.StoreError(
                f"cell {self.spec.cell} has a checkpoint at iteration {start}, "
                f"beyond run.iterations={self.run.iterations}"
            )
        return start, [tuple(r) for r in checkpoint["rows"]]

    def evaluate(self, agent, test_suite, iteration: int, env_steps: int) -> list[tuple]:
        """Periodic evaluation: every evaluated method of the recipe, a short adaptation per test task,
        the last trial's return and success (train.csv rows)."""
        self.progress(phase="evaluate", iteration=iteration, env_steps=env_steps)
        state = agent.state_dict()
        rows = []
        tasks = list(test_suite.task_ids)[: self.run.eval_tasks]
        for method in sorted(self.spec.evaluated):
            evaluator = make_agent(
                method,
                self.spec.seeds.evaluation_agent(method),
                self.run.device,
                self.spec.evaluated[method],
                state,
                (test_suite,),
            )
            sessions = [
                Session(
                    evaluator,
                    test_suite,
                    task_id,
                    self.spec.seeds.evaluation_rollout(method, iteration, task_id),
                    test_suite.demonstration(task_id),
                    self.run.sim_threads,
                )
                for task_id in tasks
            ]
            for task_id, trials in zip(tasks, run_together(sessions, self.run.eval_trials), strict=True):
                last = trials[-1][0]
                rows += [
                    (iteration, env_steps, method, task_id, "eval_return", float(last.episode_return)),
                    (iteration, env_steps, method, task_id, "eval_success", float(last.succeeded)),
                ]
        return rows

    def encoder_information(
        self, agent, train_suite, train_ids, test_suite, iteration: int, env_steps: int
    ) -> list[tuple]:
        """What the agent's TEN knows about the goal (``benchmark.runner.encoder_info``; train.csv rows)."""
        return encoder_info.encoder_rows(
            agent,
            self.spec.recipe,
            iteration,
            env_steps,
            train_suite,
            list(train_ids),
            test_suite,
            list(test_suite.task_ids),
        )

    # -- adaptation ----------------------------------------------------------------------------

    def adapt(self, suites, trained_state: dict[str, Any] | None) -> list[tuple]:
        """Adaptation on the cell's suite's test tasks (``sessions.adaptation_rows``): adapt.csv rows."""
        suite = suites.load(self.spec.cell.suite, "test", self.run.task_seed)
        trials = self.run.adapt_trials
        return adaptation_rows(
            self.spec,
            suite,
            trained_state,
            lambda k: self.progress(phase="adapt", trial=k + 1, trials=trials),
        )


def run_cell(spec: CellSpec, report: Callable[[str], None] | None = None) -> str:
    """Run one cell in this process and return its folder (the task every backend executes).

    On failure the cell's progress file records the error (for ``status``) and it is re-raised.
    """
    load_torch_before_mujoco()  # before the user's modules or tasks load dm_control (EGL)
    import_modules(spec.run.imports)
    runner = CellRunner(spec, report)
    try:
        return str(runner.execute())
    except BaseException as err:
        store.write_progress(
            Path(spec.profile_dir),
            spec.cell,
            state="failed",
            host=socket.gethostname(),
            pid=os.getpid(),
            started=runner.started,
            error=f"{type(err).__name__}: {err}".splitlines()[0],
        )
        raise
