"""The sweep that chose MRPL-Spiral's ``approach_press_max``, on sim train tasks only.

``python -m tools.tune_spiral_descent [--out results/spiral_residual_tuning] [--episodes 10] [--seed 0]``

(the defaults are the arguments of the run that wrote ``results/spiral_residual_tuning/sim-train.csv``)

``approach_press_max`` bounds how deep below the peg MRPL-Spiral's residual may put the set-point
while the spiral approaches the board (``agents.spiral_residual.SpiralBase.limit``). A trained
residual is costly to sweep, so a scripted stand-in takes its place: a residual that always asks
for the fullest descent, which the base's ``limit`` cuts to the bound, so each row scores the
fastest approach the bound allows. Every bound, and HE-Spiral itself (bound 0: no residual), runs
``--episodes`` episodes of each of the 40 ``train`` tasks of ``sim`` (suite seed 0) from the same
resets (``suite.sampler(seed)``), the test split never; ``pegs14`` has no train split and is not
read. The winner is ``tools.tune_spiral``'s rule: the best success, then among the bounds within
one binomial standard error of it the fewest mean insertion steps.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from agents.probe_baselines import SpiralConfig, SpiralPolicy
from agents.spiral_residual import SpiralBase
from benchmark import store
from tasks import suites
from tasks.controllers import ACTION_LIMIT, demonstration_goal
from tools.tune_spiral import winner

MM = 1e-3
SUITE, SPLIT, SUITE_SEED = suites.the(suites.PAPER_TEXT), "train", 0
BOUNDS_MM = (0.4, 0.5, 0.6, 0.8)
COLUMNS = ("press_max_mm", "episodes", "success", "success_se", "mean_insertion_step", "chosen")


class FullDescent:
    """HE-Spiral with a residual that asks for the fullest descent on every row the base opens to
    it, as ``SpiralBase`` lets it through (``gate``, ``limit``, ``executed``), the way
    ``agents.tcrp_policy.TCRPPolicy`` adds a learned one."""

    def __init__(self, goals: dict[int, np.ndarray], press_max: float) -> None:
        self._goals = goals
        self._press_max = press_max
        self._base: SpiralBase | None = None

    def reset(self, task_ids: Sequence[int]) -> None:
        rows = np.array([self._goals[int(t)] for t in task_ids])
        self._base = SpiralBase(rows, press_max=self._press_max, lateral=False)
        self._base.reset(task_ids)

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        base = self._base.act(obs, step)
        u = np.zeros_like(base)
        u[:, 2] = -ACTION_LIMIT
        action = base + np.where(self._base.gate[:, None], self._base.limit(u), 0.0)
        self._base.executed(action)
        return action


def score(press_max_mm: float, episodes: int, seed: int) -> dict:
    """One row: zero-trial success and mean insertion step at one bound (0: HE-Spiral alone)."""
    suite = suites.load(SUITE, SPLIT, SUITE_SEED)
    goals = {t: demonstration_goal(suite.demonstration(t)) for t in suite.task_ids}
    policy = FullDescent(goals, press_max_mm * MM) if press_max_mm else SpiralPolicy(SpiralConfig(), goals)
    trajectories = suite.sampler(seed).rollouts(suite.task_ids, policy, episodes)
    p = float(np.mean([t.succeeded for t in trajectories]))
    steps = [t.insertion_step for t in trajectories if t.succeeded]
    n = len(trajectories)
    return dict(
        press_max_mm=press_max_mm,
        episodes=n,
        success=p,
        success_se=math.sqrt(p * (1 - p) / n),
        mean_insertion_step=float(np.mean(steps)) if steps else math.nan,
        chosen=0,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/spiral_residual_tuning"))
    parser.add_argument("--episodes", type=int, default=10, help="episodes per train task and bound")
    parser.add_argument("--seed", type=int, default=0, help="the sampler seed of the resets")
    args = parser.parse_args(argv)
    rows = []
    for bound in (0.0, *BOUNDS_MM):
        rows.append(score(bound, args.episodes, args.seed))
        row = rows[-1]
        print(f"bound {bound:.1f} mm: success {row['success']:.3f}, steps {row['mean_insertion_step']:.2f}")
    winner(rows[1:])["chosen"] = 1
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{SUITE}-{SPLIT}.csv"
    store.write_atomic(path, store.csv_bytes(COLUMNS, [[row[c] for c in COLUMNS] for row in rows]))
    chosen = next(r for r in rows if r["chosen"])
    print(f"chosen: {chosen['press_max_mm']:.1f} mm; wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
