"""``python -m benchmark render``: a picture or a video of a method's policy on one task.

The policy is the one the method would use at a given adaptation trial: the trained model of the
run (loaded by ``benchmark.store.load_trained_state`` from its recipe owner's final checkpoint, as
the cell loads it; baselines need none), adapted on the chosen test task for ``trial`` trials by
the agent and session of the cell's first session (``benchmark.runner.sessions``). Trial ``trial`` is then
rolled out in a dm_env of that task whose reset is drawn from the session's own sampler stream
(a copy of its generator as the trial would draw it), with the session's policy and its random
streams as the cell used them: the rendered episode is the trial the cell logged in ``adapt.csv``
(session 0), step for step, which ``EpisodeRecord`` lets a caller check. A PNG shows the episode's start,
its end (the default), or a strip of frames spread evenly over the episode, start and end
included, so that one picture tells how the insertion went.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from benchmark import store
from benchmark.config import ConfigError, RunConfig, build_dataclass
from benchmark.runner.seeds import CellSeeds
from benchmark.runner.sessions import adaptation_agent, adaptation_session
from benchmark.store import CellId
from tasks.policy import reward_observer
from tasks.runtime import DEFAULT_RUNTIME

FRAMES = ("start", "end", "strip")
"""What a PNG shows: the first state, the last one, or ``strip_count`` frames side by side."""
SEPARATOR = 4
"""White pixels between the frames of a strip."""


@dataclass
class EpisodeRecord:
    """What a rendered episode did: the states it saw, the actions it executed, its rewards."""

    states: list[np.ndarray] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)


class _RecordingEnv:
    """The dm_env with its resets and steps written to an ``EpisodeRecord`` (rendering reads through)."""

    def __init__(self, env, record: EpisodeRecord) -> None:
        self._env, self._record = env, record

    def __getattr__(self, name: str):
        return getattr(self._env, name)

    def reset(self):
        timestep = self._env.reset()
        self._record.states.append(np.array(timestep.observation["state"], copy=True))
        return timestep

    def step(self, action):
        timestep = self._env.step(action)
        self._record.actions.append(np.array(self._env.last_info["action"], copy=True))
        self._record.rewards.append(float(timestep.reward))
        self._record.states.append(np.array(timestep.observation["state"], copy=True))
        return timestep


class _RewardTellingEnv:
    """The dm_env that tells the policy each step's reward, as the rollouts do (``observe_reward``),
    so that a replayed trial of a policy that reads rewards (``he-probe``) is the logged one."""

    def __init__(self, env, observer) -> None:
        self._env, self._observer, self._step = env, observer, 0

    def __getattr__(self, name: str):
        return getattr(self._env, name)

    def reset(self):
        self._step = 0
        return self._env.reset()

    def step(self, action):
        timestep = self._env.step(action)
        self._observer(np.array([float(timestep.reward)]), self._step)
        self._step += 1
        return timestep


def _trained_state(profile_dir: Path, suite_name: str, method: str, seed: int) -> tuple[dict | None, dict]:
    """The trained state ``method``'s cells on ``suite_name`` use, and the config recorded for the
    method in the cell of the suite that trains its models (as the runner's grid pairs them)."""
    from tasks import suites

    trained_on = suites.info(suite_name).trained_on
    folder = store.cell_dir(profile_dir, CellId(trained_on, method, seed))
    state = store.inspect_logs(folder)
    if state.state != "done":
        detail = f" ({state.reason})" if state.reason else ""
        raise ConfigError(f"no finished cell {folder}{detail}: run it first")
    config = store.read_config(folder)
    recipe = config.get("recipe")
    if recipe is None:
        return None, config
    owner = CellId(trained_on, recipe, seed)
    trained = store.load_trained_state(profile_dir, owner, config["run"]["iterations"], f"rendering {method}")
    return trained, config


def check_request(out: Path, trial: int, frames: str | None, strip_count: int) -> str | None:
    """Check the options of a picture before any work; returns the frames a PNG shows (None: video)."""
    if out.suffix not in (".png", ".mp4", ".gif"):
        raise ConfigError(f"--out must end in .png, .mp4 or .gif, got {out.name!r}")
    if trial < 0:
        raise ConfigError(f"--trial must be >= 0, got {trial}")
    if frames is not None and frames not in FRAMES:
        raise ConfigError(f"--frames must be one of {', '.join(FRAMES)}, got {frames!r}")
    if out.suffix != ".png":
        if frames is not None:
            raise ConfigError(f"--frames is for a .png picture; a video ({out.suffix}) shows every step")
        return None
    if strip_count < 2:
        raise ConfigError(f"--strip-count must be at least 2 (the start and the end), got {strip_count}")
    if out.is_dir():
        raise ConfigError(f"--out {out} is a folder, not a file")
    store.check_writable(out.parent, "the picture")
    return frames or "end"


def strip_indices(steps: int, count: int) -> list[int]:
    """``count`` frame indices spread evenly over ``0 .. steps`` (both ends included, no repeats)."""
    return sorted({int(round(i)) for i in np.linspace(0, steps, min(count, steps + 1))})


def side_by_side(images: list[np.ndarray], gap: int = SEPARATOR) -> np.ndarray:
    """Images of one height next to each other with white gaps between them."""
    height, _, channels = images[0].shape
    white = np.full((height, gap, channels), 255, dtype=images[0].dtype)
    parts: list[np.ndarray] = []
    for index, image in enumerate(images):
        if index:
            parts.append(white)
        parts.append(image)
    return np.concatenate(parts, axis=1)


def _trial_policy(
    results: Path,
    profile: str,
    suite_name: str,
    method: str,
    seed: int,
    task: str | None,
    trial: int,
    device: str,
    reset_rng=None,
):
    """``method``'s policy of trial ``trial`` on ``task`` (reset), a dm_env of that task whose next reset
    is the one that trial drew (or, given ``reset_rng``, the one that generator draws), and that
    generator (a copy, for a second method on the same reset)."""
    from tasks import suites

    state, config = _trained_state(Path(results) / profile, suite_name, method, seed)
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

    # the agent and the sampler of session 0 of the cell, and the trials before the one shown
    seeds = CellSeeds.of(seed, suite_name, method, config.get("recipe"))
    agent = adaptation_agent(method, seeds, 0, device, config["method_config"], state, suite)
    session = adaptation_session(
        agent, suite, task_id, seeds, 0, suite.demonstration(task_id), run.sim_threads
    )
    session.run(trial)
    policy = session.policy()
    policy.reset([task_id])
    # The next reset the session's sampler would draw is trial ``trial``'s: draw it from a copy.
    rng = copy.deepcopy(session.sampler.rng if reset_rng is None else reset_rng)
    env = suite.env(task_id)
    env.reseed(copy.deepcopy(rng))
    return policy, env, rng


def _driven(env, policy, record: EpisodeRecord | None = None):
    """``env`` as ``policy`` sees it (recorded into ``record``, its rewards told to a policy that reads
    them) and the one-state act function that drives it."""
    if record is not None:
        env = _RecordingEnv(env, record)
    observer = reward_observer(policy)
    if observer is not None:
        env = _RewardTellingEnv(env, observer)

    def act(state_vector, step):
        return policy.act(state_vector[None, :], step)[0]

    return env, act


def _strip(env, act, strip_count: int) -> np.ndarray:
    """One episode of ``act`` in ``env`` as ``strip_count`` frames, spread over it, side by side."""
    from tasks import render

    timestep = env.reset()
    pictures, step = [render.frame(env)], 0
    while not timestep.last():
        timestep = env.step(act(timestep.observation["state"], step))
        step += 1
        pictures.append(render.frame(env))
    return side_by_side([pictures[i] for i in strip_indices(len(pictures) - 1, strip_count)])


def render_beside(
    results: Path,
    profile: str,
    suite_name: str,
    methods: tuple[str, str],
    seed: int,
    task: str | None,
    trial: int,
    out: Path,
    device: str = DEFAULT_RUNTIME.device,
    strip_count: int = 6,
) -> Path:
    """Two methods' trial ``trial`` on ``task``, on the reset the first method's trial drew: a PNG of
    two strips of ``strip_count`` frames, the first method's above the second's (what a learned
    policy does differently from a baseline, from the same start)."""
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise ConfigError(f"render --beside writes a .png, not {out.name!r}")
    check_request(out, trial, "strip", strip_count)
    first, env, rng = _trial_policy(results, profile, suite_name, methods[0], seed, task, trial, device)
    second, other_env, _ = _trial_policy(
        results, profile, suite_name, methods[1], seed, task, trial, device, reset_rng=rng
    )
    top = _strip(*_driven(env, first), strip_count)
    bottom = _strip(*_driven(other_env, second), strip_count)
    white = np.full((SEPARATOR, top.shape[1], top.shape[2]), 255, dtype=top.dtype)
    import imageio.v2 as imageio

    out.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(out, np.concatenate([top, white, bottom], axis=0), format="png")
    return out


def render_policy(
    results: Path,
    profile: str,
    suite_name: str,
    method: str,
    seed: int,
    task: str | None,
    trial: int,
    out: Path,
    device: str = DEFAULT_RUNTIME.device,
    frames: str | None = None,
    strip_count: int = 6,
    record: EpisodeRecord | None = None,
) -> Path:
    """Render ``method``'s policy of trial ``trial`` on ``task`` (an id or a label) to ``out``.

    A ``.png`` shows ``frames``: ``start``, ``end`` (the default) or ``strip`` (``strip_count``
    frames spread over the episode); a ``.mp4`` or ``.gif`` shows every step. ``record``, when
    given, receives the episode's states, executed actions and rewards (the logged trial's).
    """
    out = Path(out)
    frames = check_request(out, trial, frames, strip_count)
    policy, env, _ = _trial_policy(results, profile, suite_name, method, seed, task, trial, device)
    env, act = _driven(env, policy, record)
    from tasks import render

    out.parent.mkdir(parents=True, exist_ok=True)
    if frames is None:
        return render.episode_video(env, act, out)
    if frames == "strip":
        import imageio.v2 as imageio

        imageio.imwrite(out, _strip(env, act, strip_count), format="png")
        return out
    timestep = env.reset()
    if frames == "start":
        return render.snapshot(env, out)
    step = 0
    while not timestep.last():
        timestep = env.step(act(timestep.observation["state"], step))
        step += 1
    return render.snapshot(env, out)
