"""What an adaptation session's own trials reveal about the goal offset, trial by trial.

``python -m tools.trial_information RESULTS_PROFILE_DIR [--suite sim] [--seeds 0 1 2]
[--sessions 5] [--trials 8] [--out FILE.csv]``

Issue 23 asks MRPL-Privileged to improve over its trials towards the Oracle. Whether any method
can depends on what the trials hold, which this measures with the trained ``mrpl-privileged``
models of a run (it needs their checkpoints, which a run writes and the shipped
``results/reference`` does not hold). For every session of the ``oracle-trials`` cells (the
cells' own seeds, tasks and sampler streams), before each trial it forms three estimates of the
goal offset from the demonstration's end state and the end states of the successful trials so
far, each of which is the goal offset up to that episode's per-reset state noise and the
clearance the peg sat in:

- ``mean``: their mean (what ``oracle-trials`` is told);
- ``midrange``: per axis the midpoint of their smallest and largest value, the estimator that
  converges fastest when the errors are bounded and uniform (an intersection of boxes);
- ``ten``: the MRPL-Privileged TEN's posterior mean of the demonstration and all trials so far.

Three policies (the same trained TCRP) are then rolled out, each told a different z: ``mean``,
``midrange`` and ``truth`` (the exact goal offset: the ceiling of this policy, which was trained
on the truth blurred by the per-reset noise). It writes, per trial, the success of each policy
and the mean horizontal error (mm) of each estimate against the truth, and prints them.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np
import torch

from agents import catalogue
from tasks import suites
from tasks.runtime import DEFAULT_RUNTIME

BRACKET = catalogue.only(lambda r: getattr(r.variant, "adaptation", None) == "trials-estimate")
"""The privileged bracket told the mean of its trials' end states (``oracle-trials``)."""
TEN = catalogue.row(BRACKET).recipe
"""The recipe whose trained model (and TEN) the bracket uses (``mrpl-privileged``)."""
POLICIES = ("mean", "midrange", "truth")
ESTIMATES = ("mean", "midrange", "ten")


def _estimate(ends: list[torch.Tensor], how: str) -> torch.Tensor:
    stacked = torch.stack(ends)
    if how == "mean":
        return stacked.mean(0)
    return 0.5 * (stacked.min(0).values + stacked.max(0).values)


def cell_sessions(profile_dir: Path, suite_name: str, seed: int, sessions_n: int, trials: int) -> list[dict]:
    """One row per (policy, session, task, trial): success and each estimate's error (mm)."""
    from tools.run_cells import rerun

    cell = rerun(profile_dir, suite_name, BRACKET, seed, "trial_information")
    ten_cell = rerun(profile_dir, suite_name, TEN, seed, "trial_information", trained=False)
    return [
        row
        for policy_name in POLICIES
        for session in range(sessions_n)
        for row in _session(cell, ten_cell, policy_name, session, seed, trials)
    ]


def _session(cell, ten_cell, policy_name: str, session: int, seed: int, trials: int) -> list[dict]:
    """The rows of session ``session`` of the bracket's cell, each trial told ``policy_name``'s z,
    the TEN (of the bracket's trained model) reading the same trials beside it."""
    from agents.privileged import end_estimate
    from benchmark.runner import sessions

    suite, device = cell.suite, DEFAULT_RUNTIME.device
    agent = sessions.adaptation_agent(
        BRACKET, cell.seeds, session, device, dict(cell.config["method_config"]), cell.state, suite
    )
    ten_agent = sessions.adaptation_agent(
        TEN, ten_cell.seeds, session, device, dict(ten_cell.config["method_config"]), cell.state, suite
    )
    runs, ten_adapters, ends, truths = [], [], [], []
    for task in sessions.adaptation_tasks(suite, cell.config["run"]["test_tasks"]):
        demonstration = suite.demonstration(task)
        runs.append(
            sessions.adaptation_session(
                agent, suite, task, cell.seeds, session, demonstration, DEFAULT_RUNTIME.sim_threads
            )
        )
        ten_adapters.append(ten_agent.adapter(task, demonstration))
        ends.append([end_estimate(demonstration)])
        truths.append(agent.true_latents([task])[0])
    rows: list[dict] = []
    for k in range(trials):
        base = {"seed": seed, "policy": policy_name, "session": session}
        rows += _trial(k, base, runs, ten_adapters, ends, truths)
    return rows


def _trial(k: int, base: dict, runs: list, ten_adapters: list, ends: list, truths: list) -> list[dict]:
    """Trial ``k`` of every task of one session: each policy told its z, the rows, then every adapter
    (and the estimates' end states) fed the trial."""
    from agents.privileged import end_estimate
    from tasks.rollout import rollouts_together

    estimates = [
        {"mean": _estimate(e, "mean"), "midrange": _estimate(e, "midrange"), "ten": ten.posterior_mean()[:2]}
        for e, ten in zip(ends, ten_adapters, strict=True)
    ]
    told = [
        t if base["policy"] == "truth" else est[base["policy"]]
        for est, t in zip(estimates, truths, strict=True)
    ]
    requests = [
        (run.sampler, [run.task_id], run.adapter.policy_for(z.clone()), 1)
        for run, z in zip(runs, told, strict=True)
    ]
    rows = []
    for i, (trajectory,) in enumerate(rollouts_together(requests)):
        row = {**base, "task": runs[i].task_id, "trial": k, "success": float(trajectory.succeeded)}
        for name in ESTIMATES:
            row[f"error_{name}_mm"] = float((estimates[i][name] - truths[i]).norm())
        rows.append(row)
        runs[i].adapter.observe(trajectory)
        ten_adapters[i].observe(trajectory)
        if trajectory.succeeded:
            ends[i].append(end_estimate(trajectory))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("profile_dir", type=Path, help="a results profile folder, e.g. results/default")
    parser.add_argument("--suite", default=suites.the(suites.PAPER_TEXT))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--sessions", type=int, default=5)
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--out", type=Path, default=None, help="write the per-trial rows here (CSV)")
    args = parser.parse_args(argv)
    from tools.run_cells import CellsMissing, profile_with_cells

    if args.sessions < 1 or args.trials < 1:
        print("error: --sessions and --trials must be at least 1", file=sys.stderr)
        return 2
    try:
        profile_dir = profile_with_cells(args.profile_dir, args.suite, (BRACKET, TEN), args.seeds)
    except CellsMissing as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.out is not None and not args.out.parent.is_dir():
        print(f"error: the folder of --out {args.out} does not exist", file=sys.stderr)
        return 2
    torch.set_num_threads(DEFAULT_RUNTIME.torch_threads)
    rows = [
        r for s in args.seeds for r in cell_sessions(profile_dir, args.suite, s, args.sessions, args.trials)
    ]
    if args.out is not None:
        with open(args.out, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    print(f"{args.suite}, seeds {args.seeds}, {args.sessions} sessions: per trial")
    header = ["trial"] + [f"success z={p}" for p in POLICIES] + [f"error {e} (mm)" for e in ESTIMATES]
    print(" | ".join(header))
    for k in range(args.trials):
        at_k = [r for r in rows if r["trial"] == k]
        cells = [str(k)]
        for p in POLICIES:
            cells.append(f"{np.mean([r['success'] for r in at_k if r['policy'] == p]):.3f}")
        mean_policy = [r for r in at_k if r["policy"] == "mean"]
        for e in ESTIMATES:
            cells.append(f"{np.mean([r[f'error_{e}_mm'] for r in mean_policy]):.2f}")
        print(" | ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
