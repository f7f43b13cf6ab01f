"""Zero-trial success of a trained MRPL-Privileged model under both readings of z at adaptation.

``python -m tools.latent_readings RESULTS_PROFILE_DIR [--suite sim] [--seeds 0 1 2] [--sessions 5]``

``latent_at_adaptation`` chooses z for a trial: the TEN posterior's mean (the default) or a sample
from it (Algorithm 2, line 7). This re-runs the zero-trial of every session of the
``mrpl-privileged`` cells of ``--suite`` with the cells' own trained models, seeds and sessions,
once per reading, and prints each success rate with its count. It needs the checkpoints, which
``tox -e reproduce`` writes and the shipped ``results/reference`` does not hold.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

from tasks.runtime import DEFAULT_RUNTIME

METHOD = "mrpl-privileged"
READINGS = ("mean", "sample")


def zero_trials(profile_dir: Path, suite_name: str, seed: int, sessions_n: int, reading: str) -> list[bool]:
    """The zero-trial outcomes of one cell's sessions with z read as ``reading``."""
    from benchmark import sessions
    from benchmark.seeds import cell_seed
    from benchmark.store import CellId, load_trained_state
    from tasks import suites

    folder = profile_dir / suite_name / METHOD / f"seed={seed}"
    config = json.loads((folder / "config.json").read_text())
    method_config = {**config["method_config"], "latent_at_adaptation": reading}
    iterations = int(config["run"]["iterations"])
    suite = suites.load(suite_name, "test", int(config["run"]["task_seed"]))
    state = load_trained_state(profile_dir, CellId(suite_name, METHOD, seed), iterations, "latent_readings")
    seed_of_cell = cell_seed(seed, suite_name, METHOD)
    wins = []
    for session in range(sessions_n):
        agent = sessions.adaptation_agent(
            METHOD, seed_of_cell, session, DEFAULT_RUNTIME.device, method_config, state, suite
        )
        for task in suite.task_ids:
            demonstration = suite.demonstration(task)
            run = sessions.adaptation_session(
                agent, suite, task, seed_of_cell, session, demonstration, DEFAULT_RUNTIME.sim_threads
            )
            wins.append(bool(run.trial()[0].succeeded))
    return wins


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("profile_dir", type=Path, help="a results profile folder, e.g. results/default")
    parser.add_argument("--suite", default="sim")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--sessions", type=int, default=5)
    args = parser.parse_args(argv)
    missing = [s for s in args.seeds if not (args.profile_dir / args.suite / METHOD / f"seed={s}").is_dir()]
    if missing:
        print(
            f"error: no {METHOD} cell of {args.suite} for seeds {missing} under {args.profile_dir}",
            file=sys.stderr,
        )
        return 2
    torch.set_num_threads(DEFAULT_RUNTIME.torch_threads)
    for reading in READINGS:
        wins = [
            w
            for s in args.seeds
            for w in zero_trials(args.profile_dir, args.suite, s, args.sessions, reading)
        ]
        print(
            f"{args.suite} {METHOD} z={reading}: zero-trial success {np.mean(wins):.3f} "
            f"({len(wins)} zero-trials)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
