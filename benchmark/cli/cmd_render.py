"""``render``: a snapshot, a strip of frames or a video of a method's policy at one adaptation trial."""

from __future__ import annotations

import argparse
import sys

from benchmark import store
from benchmark.cli.common import parse_seeds
from benchmark.cli.parser import DEFAULT_PROFILE
from benchmark.config import ConfigError


def cmd_render(args: argparse.Namespace) -> int:
    from benchmark.runner.render_trial import render_policy
    from tasks import suites

    seed = parse_seeds([args.seed])[0]
    if args.suite not in suites.names():
        raise ConfigError(f"unknown suite {args.suite!r} (known: {', '.join(suites.names())})")
    profile = store.profile_or_last_run(args.results, args.profile, DEFAULT_PROFILE, "profile")
    if args.beside is not None:
        from benchmark.runner.render_trial import render_beside

        if args.frames not in (None, "strip"):
            raise ConfigError(f"render --beside draws strips of frames, not --frames {args.frames}")
        path = render_beside(
            args.results,
            profile,
            args.suite,
            (args.method, args.beside),
            seed,
            args.task,
            args.trial,
            args.out,
            args.device,
            args.strip_count,
        )
        print(f"wrote {path}", file=sys.stderr)
        return 0
    path = render_policy(
        args.results,
        profile,
        args.suite,
        args.method,
        seed,
        args.task,
        args.trial,
        args.out,
        args.device,
        args.frames,
        args.strip_count,
    )
    print(f"wrote {path}", file=sys.stderr)
    return 0
