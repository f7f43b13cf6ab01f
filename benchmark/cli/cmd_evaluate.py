"""``evaluate``: the zero-shot score of a plain policy (no agent) on every task of a suite."""

from __future__ import annotations

import argparse
import importlib

from benchmark.config import ConfigError


def _policy_name(spec: str) -> tuple[str, str]:
    """``MODULE:NAME`` as its two parts."""
    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise ConfigError(f"--policy must be MODULE:NAME, got {spec!r}")
    return module, name


def _policy(spec: str):
    """The policy ``MODULE:NAME`` makes, called without arguments; a bad one is a one-line error."""
    module, name = _policy_name(spec)
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"cannot import --policy {spec}: {type(err).__name__}: {err}") from None
    try:
        policy = factory()
    except TypeError as err:
        raise ConfigError(f"--policy {spec} must be callable without arguments: {err}") from None
    missing = [name for name in ("reset", "act") if not callable(getattr(policy, name, None))]
    if missing:
        raise ConfigError(
            f"--policy {spec} made a {type(policy).__name__}, which has no {' or '.join(missing)}: "
            f"a tasks.policy.Policy has reset(task_ids) and act(obs, step), obs an (N, 3) batch"
        )
    return policy


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Score a user's policy with ``tasks.evaluate.evaluate(policy, suite, episodes, seed)``."""
    from tasks import suites
    from tasks.evaluate import evaluate

    _policy_name(args.policy)  # checked first: the cheapest mistake to name
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be a positive integer, got {args.episodes}")
    try:
        suite = suites.load(args.suite, args.split, args.task_seed)
    except KeyError as err:  # an unknown suite or split: the user's input
        raise ConfigError(err.args[0]) from None
    print(evaluate(_policy(args.policy), suite, episodes=args.episodes, seed=args.seed))
    return 0
