"""The sweep that chose HE-Spiral's settings (``agents.probe_baselines.SpiralConfig``), on sim train tasks.

``python -m tools.tune_spiral [--out results/spiral_tuning] [--episodes 5] [--seed 0]``

The spiral is tuned on the 40 tasks of the ``train`` split of ``sim`` (suite seed 0) and never on a
test split: every configuration runs ``--episodes`` episodes of every train task from the same
resets (``suite.sampler(seed)``), each task's demonstration read as HE-DG reads it
(``tasks.controllers.demonstration_goal``), and scores zero-trial success and mean insertion step.

Two stages, the second around the first's winner:

1. ``press`` x ``pitch`` x ``arc_step`` on a 3 x 3 x 3 grid (0.25, 0.5, 0.75 mm; 0.5, 0.75, 1.0 mm;
   0.5, 1.0, 1.5 mm), at ``max_radius`` 3 mm and ``drop_depth`` 0.25 mm (0.15 mm where the press is
   0.25 mm: the drop-in threshold must be under the press);
2. at the winner's press, pitch and arc: ``max_radius`` 2, 2.5, 3, 3.5 mm and ``drop_depth`` 0.1,
   0.15, 0.25, 0.4 mm (those under the press).

The winner of a stage is the configuration with the highest success; among those within one
binomial standard error of it (sqrt(p (1 - p) / n)) the one with the fewest mean insertion steps.
Rows are written to ``<out>/sim-train.csv`` (one per configuration and stage, ``chosen`` = 1 on
each stage's winner), so the choice can be re-read without re-running.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import time
from pathlib import Path

import numpy as np

from agents.probe_baselines import SpiralConfig, SpiralPolicy
from benchmark import store
from tasks import suites
from tasks.controllers import demonstration_goal

MM = 1e-3
SUITE, SPLIT, SUITE_SEED = suites.the(suites.PAPER_TEXT), "train", 0
COLUMNS = (
    "stage",
    "press_mm",
    "pitch_mm",
    "arc_step_mm",
    "max_radius_mm",
    "drop_depth_mm",
    "episodes",
    "success",
    "success_se",
    "mean_insertion_step",
    "chosen",
)


def score(config: SpiralConfig, episodes: int, seed: int) -> tuple[float, float, int]:
    """Zero-trial success, mean insertion step (1-based, successes only) and episode count of
    ``config`` on every ``sim`` train task, ``episodes`` each, from ``suite.sampler(seed)``'s resets."""
    suite = suites.load(SUITE, SPLIT, SUITE_SEED)
    goals = {t: demonstration_goal(suite.demonstration(t)) for t in suite.task_ids}
    trajectories = suite.sampler(seed).rollouts(suite.task_ids, SpiralPolicy(config, goals), episodes)
    success = [t.succeeded for t in trajectories]
    steps = [int(np.argmax(t.success)) + 1 for t in trajectories if t.succeeded]
    return float(np.mean(success)), float(np.mean(steps)) if steps else math.nan, len(trajectories)


def winner(rows: list[dict]) -> dict:
    """The highest success; among the rows within one standard error of it, the fewest steps."""
    best = max(rows, key=lambda r: r["success"])
    close = [r for r in rows if r["success"] >= best["success"] - best["success_se"]]
    return min(close, key=lambda r: (r["mean_insertion_step"], -r["success"]))


def run_stage(stage: int, configs: list[SpiralConfig], episodes: int, seed: int) -> list[dict]:
    rows = []
    for config in configs:
        start = time.perf_counter()
        success, steps, n = score(config, episodes, seed)
        rows.append(
            dict(
                stage=stage,
                press_mm=config.press / MM,
                pitch_mm=config.pitch / MM,
                arc_step_mm=config.arc_step / MM,
                max_radius_mm=config.max_radius / MM,
                drop_depth_mm=config.drop_depth / MM,
                episodes=n,
                success=success,
                success_se=math.sqrt(success * (1 - success) / n),
                mean_insertion_step=steps,
                chosen=0,
            )
        )
        print(
            f"stage {stage}: press {config.press / MM:.2f} pitch {config.pitch / MM:.2f} arc "
            f"{config.arc_step / MM:.2f} radius {config.max_radius / MM:.2f} drop "
            f"{config.drop_depth / MM:.2f} mm: success {success:.3f}, steps {steps:.1f} "
            f"({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    winner(rows)["chosen"] = 1
    return rows


def stage_one() -> list[SpiralConfig]:
    base = SpiralConfig()
    grid = itertools.product((0.25, 0.5, 0.75), (0.5, 0.75, 1.0), (0.5, 1.0, 1.5))
    return [
        dataclasses.replace(
            base,
            press=press * MM,
            pitch=pitch * MM,
            arc_step=arc * MM,
            max_radius=3.0 * MM,
            drop_depth=(0.25 if press > 0.25 else 0.15) * MM,
        )
        for press, pitch, arc in grid
    ]


def stage_two(best: dict) -> list[SpiralConfig]:
    base = SpiralConfig(
        press=best["press_mm"] * MM,
        pitch=best["pitch_mm"] * MM,
        arc_step=best["arc_step_mm"] * MM,
        drop_depth=min(0.25, 0.6 * best["press_mm"]) * MM,
    )
    configs = []
    for radius, drop in itertools.product((2.0, 2.5, 3.0, 3.5), (0.1, 0.15, 0.25, 0.4)):
        if drop < best["press_mm"] and radius >= best["pitch_mm"]:
            configs.append(dataclasses.replace(base, max_radius=radius * MM, drop_depth=drop * MM))
    return configs


def write(rows: list[dict], out: Path) -> Path:
    """The rows as one CSV, written atomically with the results store's exact float format."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{SUITE}-{SPLIT}.csv"
    store.write_atomic(path, store.csv_bytes(COLUMNS, [[row[c] for c in COLUMNS] for row in rows]))
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/spiral_tuning"))
    parser.add_argument("--episodes", type=int, default=5, help="episodes per train task and configuration")
    parser.add_argument("--seed", type=int, default=0, help="the sampler seed of the resets")
    args = parser.parse_args(argv)
    rows = run_stage(1, stage_one(), args.episodes, args.seed)
    best = next(r for r in rows if r["chosen"])
    rows += run_stage(2, stage_two(best), args.episodes, args.seed)
    final = next(r for r in rows if r["chosen"] and r["stage"] == 2)
    path = write(rows, args.out)
    print(
        f"chosen: press {final['press_mm']:.2f}, pitch {final['pitch_mm']:.2f}, arc "
        f"{final['arc_step_mm']:.2f}, max radius {final['max_radius_mm']:.2f}, drop "
        f"{final['drop_depth_mm']:.2f} mm: success {final['success']:.3f} over {final['episodes']} "
        f"episodes, {final['mean_insertion_step']:.1f} steps; wrote {path}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
