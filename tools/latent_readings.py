"""Zero-trial success of trained TEN models under both readings of z at adaptation.

``python -m tools.latent_readings RESULTS_PROFILE_DIR [--suite sim] [--methods mrpl-privileged mrpl]
[--seeds 0 1 2] [--sessions 5]``

At adaptation z can be read as the TEN posterior's mean or as a sample from it (Algorithm 2,
line 7). MRPL-Privileged reads the mean by default (its ``latent_at_adaptation``), the paper's MRPL
family a sample. This re-runs the zero-trial of every session of the cells of each method on
``--suite`` with the cells' own trained models, seeds and sessions, once per reading, and prints
each success rate with its count: for the privileged methods through their config field, for the
MRPL family (``mrpl``, ``mrpl-demo-aim``, ...) by handing the session's adapter the posterior mean
(``MRPLAdapter.posterior_mean``) in place of its draw. It needs the trained models' checkpoints,
which a run writes and the shipped ``results/reference`` does not hold.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from agents import catalogue
from tasks import suites
from tasks.runtime import DEFAULT_RUNTIME

METHODS = tuple(
    sorted(
        catalogue.matching(lambda r: any(a.ablation_of == r.name for a in catalogue.BUILTINS)),
        key=lambda name: not catalogue.row(name).privileged,
    )
)
"""The methods with a TEN whose ablations are run: MRPL-Privileged first, then the paper's MRPL."""
READINGS = ("mean", "sample")


def zero_trials(
    profile_dir: Path, suite_name: str, method: str, seed: int, sessions_n: int, reading: str
) -> list[bool]:
    """The zero-trial outcomes of one cell's sessions with z read as ``reading``."""
    from agents import registry
    from benchmark.runner import sessions
    from tools.run_cells import rerun

    cell = rerun(profile_dir, suite_name, method, seed, "latent_readings")
    config, suite, state, seeds = cell.config, cell.suite, cell.state, cell.seeds
    privileged = registry.info(method).privileged
    method_config = dict(config["method_config"])
    if privileged:
        method_config["latent_at_adaptation"] = reading
    wins = []
    for session in range(sessions_n):
        agent = sessions.adaptation_agent(
            method, seeds, session, DEFAULT_RUNTIME.device, method_config, state, suite
        )
        for task in sessions.adaptation_tasks(suite, config["run"]["test_tasks"]):
            demonstration = suite.demonstration(task)
            run = sessions.adaptation_session(
                agent, suite, task, seeds, session, demonstration, DEFAULT_RUNTIME.sim_threads
            )
            if reading == "mean" and not privileged:
                policy = run.adapter.policy_for(run.adapter.posterior_mean())
            else:
                policy = run.policy()
            wins.append(bool(run.sampler.rollouts([task], policy, 1)[0].succeeded))
    return wins


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "profile_dir",
        type=Path,
        help="a results profile folder, e.g. results/default, or a folder holding one (as figures reads)",
    )
    parser.add_argument("--suite", default=suites.the(suites.PAPER_TEXT))
    parser.add_argument("--methods", nargs="+", default=list(METHODS), help="methods with a TEN")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--sessions", type=int, default=5)
    args = parser.parse_args(argv)
    from agents import registry
    from tools.run_cells import CellsMissing, profile_with_cells

    unknown = [m for m in args.methods if m not in registry.names()]
    if unknown:
        print(f"error: unknown method(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    try:
        profile_dir = profile_with_cells(args.profile_dir, args.suite, args.methods, args.seeds)
    except CellsMissing as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    torch.set_num_threads(DEFAULT_RUNTIME.torch_threads)
    for method in args.methods:
        for reading in READINGS:
            wins = [
                w
                for s in args.seeds
                for w in zero_trials(profile_dir, args.suite, method, s, args.sessions, reading)
            ]
            print(
                f"{args.suite} {method} z={reading}: zero-trial success {np.mean(wins):.3f} "
                f"({len(wins)} zero-trials)"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
