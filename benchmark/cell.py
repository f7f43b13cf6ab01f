"""One cell of the grid: train its recipe (resumably), evaluate it on the way, adapt, write the logs.

A cell is idempotent: run twice, it does its work once. It can run in any process (the backends
pickle a :class:`CellSpec`), so everything it needs is in the spec and everything it produces is in
its folder. The seeds of every draw come from the cell's identity (``benchmark.seeds``), and each
adaptation session rolls out through its own freshly seeded sampler, so no result depends on
which process ran the cell, on what ran before it, or on whether it was interrupted.

Recipe owners (``mrpl``, ``mrpl-noresi``, ``maml``, ...) train on the training tasks of a suite that
trains (``sim``, ``sim-tasknoise``) for ``iterations`` iterations of Algorithm 1, evaluate every
protocol that shares the recipe every ``eval_every`` iterations, and checkpoint every
``checkpoint_every``; a killed run restarts from the newest good checkpoint, whose training rows
travel inside it. Every other method loads the final checkpoint of its owner's cell on the suite
that trains its models, and ``pegs14`` cells load the ``sim`` model without further training (as
the paper deploys its simulated policy). Privileged methods (``agents.registry``) are handed the
suites' ``TaskOracle``; no other method ever is.
"""

from __future__ import annotations

import copy
import importlib
import importlib.metadata
import os
import platform
import socket
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from benchmark import store
from benchmark.config import RunConfig
from benchmark.seeds import cell_seed, derive_seed, session_seed, training_seed
from benchmark.store import CellId

TRAINING_FIELDS = ("iterations", "train_tasks", "eval_every", "eval_trials", "eval_tasks", "task_seed")
"""Run settings a trained model depends on (part of the config of every cell that uses one)."""
ADAPTATION_FIELDS = ("adapt_trials", "test_tasks", "sessions", "task_seed", "torch_threads", "device")
"""Run settings every cell's adaptation depends on."""
CHECKPOINT_KEYS = ("iteration", "env_steps", "agent", "sampler", "rows")
PACKAGES = ("mrpl-bench", "numpy", "scipy", "torch", "mujoco", "dm-control", "pandas", "ray")


@dataclass(frozen=True)
class CellSpec:
    """Everything a worker needs to run one cell (picklable, no open resources)."""

    cell: CellId
    profile_dir: str
    run: RunConfig
    method_config: dict[str, Any]
    recipe: str | None
    """The recipe whose trained model this cell uses; None for methods that learn nothing."""
    trains: bool
    """True in the ``sim`` cell of a recipe's owner: the one cell that meta-trains the recipe."""
    protocols: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Owner cells: every method sharing the recipe, with its config, for periodic evaluation."""
    owner: CellId | None = None
    """The cell whose final checkpoint this cell loads (None for owners and baselines)."""
    config: dict[str, Any] = field(default_factory=dict)
    """The content of config.json: what the results depend on."""
    code: dict[str, Any] = field(default_factory=dict)
    """Git commit and dirty flag of the code, taken once by the driver (for the manifest)."""

    @property
    def folder(self) -> Path:
        return store.cell_dir(Path(self.profile_dir), self.cell)

    @property
    def deps(self) -> tuple[CellId, ...]:
        return (self.owner,) if self.owner is not None else ()

    @property
    def seed(self) -> int:
        return cell_seed(self.cell.seed, self.cell.suite, self.cell.method)


def cell_config(cell: CellId, run: RunConfig, method_config: dict[str, Any], recipe: str | None,
                recipe_config: dict[str, Any] | None) -> dict[str, Any]:
    """The content of config.json: the cell's identity, the run settings its results depend on,
    its method config and, for a method that loads a trained model, the config that trained it."""
    settings = asdict(run)
    fields = list(ADAPTATION_FIELDS)
    if recipe is not None:
        fields += [f for f in TRAINING_FIELDS if f not in fields]
    config: dict[str, Any] = {
        "suite": cell.suite,
        "method": cell.method,
        "seed": cell.seed,
        "cell_seed": cell_seed(cell.seed, cell.suite, cell.method),
        "run": {name: settings[name] for name in sorted(fields)},
        "method_config": method_config,
        "recipe": recipe,
    }
    if recipe is not None:
        config["training_seed"] = training_seed(cell.seed, recipe)
        config["recipe_config"] = recipe_config
    return config


# ---------------------------------------------------------------------------------------------
# Adaptation: Algorithm 2's protocol through the Adapter


def run_session(agent, suite, task_id: int, trials: int, seed: int, demonstration,
                threads: int = 1) -> list[tuple[Any, int]]:
    """One adaptation session: ``trials`` trials of ``agent`` on ``task_id`` with a fresh sampler.

    Returns (trajectory, adaptation env steps so far) per trial; trial 0 is the zero-trial, which
    only the demonstration (if the method reads one) precedes.
    """
    sampler = suite.sampler(seed, threads=threads)
    adapter = agent.adapter(task_id, demonstration if agent.uses_demonstration else None)
    out = []
    for _ in range(trials):
        trajectory = sampler.rollouts([task_id], adapter.policy(), 1)[0]
        adapter.observe(trajectory)
        out.append((trajectory, int(sampler.env_steps)))
    return out


def trial_rows(task_id: int, label: str, session: int, trial: int, env_steps: int, trajectory) -> list[tuple]:
    """The adapt.csv rows of one trial (return, success, insertion step, peak force)."""
    peak = trajectory.info.get("peak_force") if trajectory.info else None
    peak_force = float(np.max(peak)) if peak is not None and len(peak) else None
    metrics = (("return", trajectory.episode_return), ("success", 1.0 if trajectory.succeeded else 0.0),
               ("insertion_step", trajectory.insertion_step), ("peak_force", peak_force))
    return [(task_id, label, session, trial, env_steps, name, None if value is None else float(value))
            for name, value in metrics]


def make_agent(method: str, seed: int, device: str, config: dict[str, Any], state: dict[str, Any] | None,
               task_suites: Sequence[Any] = ()):
    """A fresh agent of ``method``, with a trained model's state loaded into it when given.

    A method registered as privileged is handed the task oracle of ``task_suites`` (the suites whose
    tasks it meets); any other method never sees it."""
    from agents import registry

    agent = registry.make(method, seed=seed, device=device, **config)
    if registry.info(method).privileged:
        oracles = [suite.oracle() for suite in task_suites]
        agent.attach_oracle(oracles[0].merged(*oracles[1:]))
    if state is not None:
        agent.load_state_dict(copy.deepcopy(state))
    return agent


# ---------------------------------------------------------------------------------------------
# The cell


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
        store.write_progress(self.profile_dir, self.spec.cell, state="running", host=socket.gethostname(),
                             pid=os.getpid(), started=self.started, **self.phase_note)

    # -- main ----------------------------------------------------------------------------------

    def execute(self) -> Path:
        import torch

        torch.set_num_threads(self.run.torch_threads)
        spec = self.spec
        state = store.inspect_cell(self.folder)
        if state.state == "done":
            return self.folder
        if store.check_config(self.folder, spec.config, spec.cell, replace=self.report):
            state = store.inspect_cell(self.folder)  # a stale unfinished cell was removed: afresh
        if state.state in ("corrupt", "partial"):
            start = "the start" if state.checkpoint_iteration is None else \
                f"its last good checkpoint (at most iteration {state.checkpoint_iteration})"
            self.report(f"cell {spec.cell}: {state.reason}; recomputing from {start}")
            store.clear_results(self.folder)
        self.progress(phase="starting")
        store.write_atomic(self.folder / "config.json", store.canonical_json(spec.config))

        from tasks import suites

        trained_state = None
        files = ["config.json"]
        if spec.trains:
            train_rows, trained_state = self.train(suites)
            store.write_atomic(self.folder / "train.csv", store.csv_bytes(store.TRAIN_COLUMNS, train_rows))
            # the final checkpoint is the trained model other cells load: guarded by the marker too
            final = store.checkpoint_path(self.folder, self.run.iterations)
            files += ["train.csv", str(final.relative_to(self.folder))]
        elif spec.owner is not None:
            trained_state = self.owner_state()
        adapt_rows = self.adapt(suites, trained_state)
        store.write_atomic(self.folder / "adapt.csv", store.csv_bytes(store.ADAPT_COLUMNS, adapt_rows))
        files.append("adapt.csv")
        store.write_atomic(self.folder / store.MANIFEST, store.canonical_json(self.manifest()))
        store.mark_done(self.folder, files)
        store.clear_progress(self.profile_dir, spec.cell)
        return self.folder

    def owner_state(self) -> dict[str, Any]:
        """The final trained state of the owner's cell (which must be complete)."""
        owner_folder = store.cell_dir(self.profile_dir, self.spec.owner)
        owner_state = store.inspect_cell(owner_folder)
        if owner_state.state != "done":
            raise RuntimeError(f"cell {self.spec.cell} needs the trained model of {self.spec.owner}, "
                               f"which is {owner_state.state}")
        path = store.checkpoint_path(owner_folder, self.run.iterations)
        return store.load_checkpoint(path, CHECKPOINT_KEYS)["agent"]

    # -- training ------------------------------------------------------------------------------

    def train(self, suites) -> tuple[list[tuple], dict[str, Any]]:
        """Algorithm 1 for ``iterations`` iterations, resuming from the newest good checkpoint."""
        spec, run = self.spec, self.run
        seed = training_seed(spec.cell.seed, spec.recipe)
        train_suite = suites.load(spec.cell.suite, "train", run.task_seed)
        test_suite = suites.load(spec.cell.suite, "test", run.task_seed)
        agent = make_agent(spec.cell.method, seed, run.device, spec.method_config, None,
                           (train_suite, test_suite))
        sampler = train_suite.sampler(derive_seed(seed, "train-sampler"), threads=run.sim_threads)
        if run.train_tasks > len(sampler.task_ids):
            raise ValueError(f"run.train_tasks={run.train_tasks}, but {spec.cell.suite} has only "
                             f"{len(sampler.task_ids)} training tasks")
        sampler.task_ids = list(sampler.task_ids)[: run.train_tasks]
        checkpoint = store.load_latest_checkpoint(self.folder, CHECKPOINT_KEYS, self.report)
        if checkpoint is not None:
            agent.load_state_dict(checkpoint["agent"])
            sampler.load_state_dict(checkpoint["sampler"])
            rows = [tuple(r) for r in checkpoint["rows"]]
            start = int(checkpoint["iteration"])
            self.resumed_from = start
            if start > run.iterations:
                raise store.StoreError(f"cell {spec.cell} has a checkpoint at iteration {start}, "
                                       f"beyond run.iterations={run.iterations}")
        else:
            start = 0
            rows = self.evaluate(agent, test_suite, 0, int(sampler.env_steps), seed)
        for iteration in range(start + 1, run.iterations + 1):
            self.progress(phase="train", iteration=iteration, iterations=run.iterations,
                          env_steps=int(sampler.env_steps))
            diagnostics = agent.train_iteration(sampler)
            env_steps = int(sampler.env_steps)
            for name in sorted(diagnostics):
                rows.append((iteration, env_steps, spec.recipe, None, name, float(diagnostics[name])))
            if iteration % run.eval_every == 0 or iteration == run.iterations:
                rows += self.evaluate(agent, test_suite, iteration, env_steps, seed)
            if iteration % run.checkpoint_every == 0 or iteration == run.iterations:
                store.save_checkpoint(self.folder, iteration, {
                    "iteration": iteration, "env_steps": env_steps, "agent": agent.state_dict(),
                    "sampler": sampler.state_dict(), "rows": [list(r) for r in rows]})
        return rows, agent.state_dict()

    def evaluate(self, agent, test_suite, iteration: int, env_steps: int, seed: int) -> list[tuple]:
        """Periodic evaluation: every protocol of the recipe, a short adaptation per test task,
        the last trial's return and success (train.csv rows)."""
        self.progress(phase="evaluate", iteration=iteration, env_steps=env_steps)
        state = agent.state_dict()
        rows = []
        tasks = list(test_suite.task_ids)[: self.run.eval_tasks]
        for method in sorted(self.spec.protocols):
            evaluator = make_agent(method, derive_seed(seed, "eval", method), self.run.device,
                                   self.spec.protocols[method], state, (test_suite,))
            for task_id in tasks:
                session = run_session(evaluator, test_suite, task_id, self.run.eval_trials,
                                      derive_seed(seed, "eval", method, iteration, task_id),
                                      test_suite.demonstration(task_id), self.run.sim_threads)
                last = session[-1][0]
                rows += [(iteration, env_steps, method, task_id, "eval_return", float(last.episode_return)),
                         (iteration, env_steps, method, task_id, "eval_success", float(last.succeeded))]
        return rows

    # -- adaptation ----------------------------------------------------------------------------

    def adapt(self, suites, trained_state: dict[str, Any] | None) -> list[tuple]:
        """Adaptation on the cell's suite's test tasks, ``run.sessions`` independent sessions each."""
        spec, run = self.spec, self.run
        suite = suites.load(spec.cell.suite, "test", run.task_seed)
        sessions = run.sessions
        tasks = list(suite.task_ids)[: run.test_tasks]
        # one agent per session, seeded by it: an adapter's own draws (z, exploration) depend on
        # its agent's seed and the task, so sessions are independent and tasks order-free
        agents = [make_agent(spec.cell.method, derive_seed(spec.seed, "agent", session), run.device,
                             spec.method_config, trained_state, (suite,)) for session in range(sessions)]
        rows = []
        for index, task_id in enumerate(tasks):
            self.progress(phase="adapt", task=index + 1, tasks=len(tasks))
            demonstration = suite.demonstration(task_id)
            label = suite.label(task_id)
            for session, agent in enumerate(agents):
                trials = run_session(agent, suite, task_id, run.adapt_trials,
                                     session_seed(spec.seed, task_id, session), demonstration,
                                     run.sim_threads)
                for trial, (trajectory, steps) in enumerate(trials):
                    rows += trial_rows(task_id, label, session, trial, steps, trajectory)
        return rows

    # -- manifest ------------------------------------------------------------------------------

    def manifest(self) -> dict[str, Any]:
        import torch

        return {
            "cell": str(self.spec.cell),
            "seed": self.spec.cell.seed,
            "cell_seed": self.spec.seed,
            "packages": package_versions(),
            "code": self.spec.code,
            "host": socket.gethostname(),
            "cpu": cpu_model(),
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
            "platform": platform.platform(),
            "torch_threads": torch.get_num_threads(),
            "device": self.run.device,
            "precision": "bfloat16" if self.spec.method_config.get("amp_bf16") else "float32",
            "start": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(self.started)),
            "wall_s": round(time.time() - self.started, 3),
            "resumed_from_iteration": self.resumed_from,
        }


def run_cell(spec: CellSpec, report: Callable[[str], None] | None = None) -> str:
    """Run one cell in this process and return its folder (the task every backend executes).

    On failure the cell's progress file records the error (for ``status``) and it is re-raised.
    """
    import_modules(spec.run.imports)
    runner = CellRunner(spec, report)
    try:
        return str(runner.execute())
    except BaseException as err:
        store.write_progress(Path(spec.profile_dir), spec.cell, state="failed", host=socket.gethostname(),
                             pid=os.getpid(), started=runner.started,
                             error=f"{type(err).__name__}: {err}".splitlines()[0])
        raise


def import_modules(names: Sequence[str]) -> None:
    """Import the run's user modules (which register methods) in this process."""
    for name in names:
        try:
            importlib.import_module(name)
        except Exception as err:  # noqa: BLE001 - any failure of a user's module is reported as such
            raise ValueError(f"cannot import module {name!r} of run.imports: "
                             f"{type(err).__name__}: {err}") from None


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()
