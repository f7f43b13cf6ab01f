"""The sweep that chose ``mrpl-demogoal``'s ``adaptation_noise_scale``, on sim train tasks only.

``python -m tools.tune_demogoal_noise --results results/reference [--scales 1 1.5 2 2.5 3] [--sessions 5]``

(the defaults are the arguments of the run that wrote ``results/demogoal_tuning/sim-train.csv``)

Adaptation does not change how the recipe trains, so the sweep reads trained models: the final
checkpoints of the ``sim/mrpl-demogoal`` cells under ``<results>/default`` (checkpoints are not
shipped; a ``tox -e reproduce`` or ``python -m benchmark run`` leaves them). For each model and
scale it adapts ``--sessions`` sessions on each of the 40 tasks of the ``train`` split of ``sim``
(suite seed 0), the test split never, each from that task's demonstration, and scores the
zero-trial (trial 0): success and mean insertion step. Every scale meets the same resets and the
same standard normal noise (the sessions' seeds depend on the model, session and task only), so
the scales differ only in how far the noise reaches.

The winner is the rule of ``tools.tune_spiral``: the highest success pooled over the models;
among the scales within one binomial standard error of it, the fewest mean insertion steps. Rows
go to ``<out>/sim-train.csv``: one per model and scale, and one pooled row per scale (``seed``
empty) with ``chosen`` = 1 on the winner.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from agents import catalogue
from agents.demogoal import DemoGoalConfig
from agents.variants import DemoGoalVariant
from benchmark import store
from benchmark.runner.seeds import sequence_seed
from benchmark.runner.sessions import make_agent, zero_trials
from benchmark.store import CellId
from tasks import suites
from tools.tune_spiral import winner

METHOD = catalogue.only(lambda r: isinstance(r.variant, DemoGoalVariant) and r.recipe == r.name)
"""The demonstration-goal recipe's owner (``mrpl-demogoal``), whose adaptation noise is swept."""
SUITE, SPLIT, SUITE_SEED, PROFILE = suites.the(suites.PAPER_TEXT), "train", 0, "default"
COLUMNS = ("seed", "scale", "episodes", "success", "success_se", "mean_insertion_step", "chosen")


def trained_model(results: Path, seed: int, iterations: int) -> tuple[dict, dict]:
    """The settings (config.json's method config) and trained state of ``sim/mrpl-demogoal`` seed
    ``seed`` under ``<results>/default``; a one-line StoreError when the model is not there."""
    owner = CellId(SUITE, METHOD, seed)
    profile_dir = Path(results) / PROFILE
    state = store.load_trained_state(profile_dir, owner, iterations, "tools.tune_demogoal_noise")
    config = store.read_config(store.cell_dir(profile_dir, owner))["method_config"]
    return config, state


def score(config: dict, state: dict, seed: int, scale: float, sessions: int) -> tuple[list[bool], list[int]]:
    """Zero-trial successes and insertion steps (successes only) of one model at one scale."""
    suite = suites.load(SUITE, SPLIT, SUITE_SEED)
    settings = dataclasses.asdict(DemoGoalConfig(**{**config, "adaptation_noise_scale": scale}))
    successes, steps = [], []
    for session in range(sessions):
        agent = make_agent(METHOD, session, "cpu", settings, state, (suite,))
        # The rollout seed of one session: the same for every scale, distinct per model, session, task.
        draws = [(t, sequence_seed(seed, session, t)) for t in suite.task_ids]
        for trajectory in zero_trials(agent, suite, draws):
            successes.append(bool(trajectory.succeeded))
            if trajectory.succeeded:
                steps.append(int(trajectory.insertion_step))
    return successes, steps


def row(seed: int | None, scale: float, successes: list[bool], steps: list[int]) -> dict:
    n = len(successes)
    p = float(np.mean(successes))
    return dict(
        seed="" if seed is None else seed,
        scale=scale,
        episodes=n,
        success=p,
        success_se=math.sqrt(p * (1 - p) / n),
        mean_insertion_step=float(np.mean(steps)) if steps else math.nan,
        chosen=0,
    )


def sweep(results: Path, seeds: list[int], scales: list[float], sessions: int, iterations: int) -> list[dict]:
    models = {seed: trained_model(results, seed, iterations) for seed in seeds}  # all found first
    rows, pooled = [], []
    for scale in scales:
        all_successes, all_steps = [], []
        for seed in seeds:
            start = time.perf_counter()
            config, state = models[seed]
            successes, steps = score(config, state, seed, scale, sessions)
            rows.append(row(seed, scale, successes, steps))
            all_successes += successes
            all_steps += steps
            print(
                f"scale {scale:g} model {seed}: success {rows[-1]['success']:.3f}, steps "
                f"{rows[-1]['mean_insertion_step']:.1f} ({time.perf_counter() - start:.0f} s)",
                flush=True,
            )
        pooled.append(row(None, scale, all_successes, all_steps))
    winner(pooled)["chosen"] = 1
    return rows + pooled


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--results", type=Path, required=True, help="results root whose default profile holds the models"
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--scales", type=float, nargs="+", default=[1.0, 1.5, 2.0, 2.5, 3.0])
    parser.add_argument("--sessions", type=int, default=5)
    parser.add_argument("--iterations", type=int, default=40, help="the checkpoint to read (run.iterations)")
    parser.add_argument("--out", type=Path, default=Path("results/demogoal_tuning"))
    args = parser.parse_args(argv)
    bad = [s for s in args.scales if not (math.isfinite(s) and s > 0)]
    if bad or args.sessions < 1:
        parser.error(f"--scales must be finite, above 0, --sessions at least 1; got {bad or args.sessions}")
    rows = sweep(args.results, args.seeds, args.scales, args.sessions, args.iterations)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{SUITE}-{SPLIT}.csv"
    store.write_atomic(path, store.csv_bytes(COLUMNS, [[r[c] for c in COLUMNS] for r in rows]))
    chosen = next(r for r in rows if r["chosen"])
    print(f"chosen: adaptation_noise_scale = {chosen['scale']:g} (pooled success {chosen['success']:.3f})")
    print(f"rows: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
