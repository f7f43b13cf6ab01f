"""``python -m benchmark render``: a picture or a video of a method's policy on one task.

The policy is the one the method would use at a given adaptation trial: the trained model of the
run (from its recipe owner's final checkpoint; baselines need none), adapted on the chosen test
task for ``trial`` trials exactly as the cell's first session did, then rolled out once more in a
dm_env of that task and rendered by ``tasks.render``.
"""

from __future__ import annotations

import json
from pathlib import Path

from benchmark import store
from benchmark.cell import CHECKPOINT_KEYS, make_agent
from benchmark.config import ConfigError, RunConfig, build_dataclass
from benchmark.seeds import cell_seed, derive_seed, session_seed
from benchmark.store import CellId


def _trained_state(profile_dir: Path, method: str, seed: int) -> tuple[dict | None, dict]:
    """The trained state and method config recorded for ``method`` in the ``sim`` cells of a run."""
    folder = store.cell_dir(profile_dir, CellId("sim", method, seed))
    if store.inspect_cell(folder).state != "done":
        raise ConfigError(f"no finished cell {folder}: run it first")
    config = json.loads((folder / "config.json").read_text())
    recipe = config.get("recipe")
    if recipe is None:
        return None, config
    owner = store.cell_dir(profile_dir, CellId("sim", recipe, seed))
    iterations = config["run"]["iterations"]
    state = store.load_checkpoint(store.checkpoint_path(owner, iterations), CHECKPOINT_KEYS)["agent"]
    return state, config


def render_policy(results: Path, profile: str, suite_name: str, method: str, seed: int, task: str | None,
                  trial: int, out: Path, device: str = "cpu") -> Path:
    """Render ``method``'s policy of trial ``trial`` on ``task`` (an id or a label) to ``out``."""
    from tasks import render, suites

    if out.suffix not in (".png", ".mp4", ".gif"):
        raise ConfigError(f"--out must end in .png, .mp4 or .gif, got {out.name!r}")
    if trial < 0:
        raise ConfigError(f"--trial must be >= 0, got {trial}")
    state, config = _trained_state(Path(results) / profile, method, seed)
    run = build_dataclass(RunConfig, config["run"], "run")
    suite = suites.load(suite_name, "test", run.task_seed)
    if task is None:
        task_id = suite.task_ids[0]
    elif task.isdigit():
        task_id = int(task)
    else:
        by_label = {suite.label(t): t for t in reversed(suite.task_ids)}  # the first of a label
        if task not in by_label:
            raise ConfigError(f"unknown task {task!r} in suite {suite_name} (labels: {', '.join(by_label)})")
        task_id = by_label[task]
    if task_id not in suite.task_ids:
        raise ConfigError(f"suite {suite_name} has no test task {task_id} (ids: {suite.task_ids})")

    own_seed = cell_seed(seed, suite_name, method)
    agent = make_agent(method, derive_seed(own_seed, "agent", 0), device, config["method_config"], state)
    demonstration = suite.demonstration(task_id)
    adapter = agent.adapter(task_id, demonstration if agent.uses_demonstration else None)
    if trial:  # the trials before the one shown, as in session 0 of the cell
        sampler = suite.sampler(session_seed(own_seed, task_id, 0))
        for _ in range(trial):
            adapter.observe(sampler.rollouts([task_id], adapter.policy(), 1)[0])
    policy = adapter.policy()
    policy.reset([task_id])
    env = suite.env(task_id, seed=session_seed(own_seed, task_id, 0))

    def act(state_vector, step):
        return policy.act(state_vector[None, :], step)[0]

    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".png":
        timestep = env.reset()
        step = 0
        while not timestep.last():
            timestep = env.step(act(timestep.observation["state"], step))
            step += 1
        return render.snapshot(env, out)
    return render.episode_video(env, act, out)

