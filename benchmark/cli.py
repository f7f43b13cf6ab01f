"""``python -m benchmark`` (and ``mrpl-bench``): run, status, render, figures, table, reproduce.

Every mistake on the command line or in a profile ends in one line on stderr that names it and a
non-zero exit, before anything is written.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from benchmark import store
from benchmark.config import ConfigError, RunConfig, field_help, load_profile, profile_names

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; inherited by spawned workers

DEFAULT_RESULTS = Path("results")
DEFAULT_FIGURES = Path("paper_figures")


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line (no usage block) and exit with status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"error: {message}\n")


def _run_fields_epilog() -> str:
    lines = ["run settings (profile [run] table, or --set run.<field>=<value>):"]
    for name, text in field_help(RunConfig).items():
        lines.append(f"  run.{name}: {text}")
    lines.append("method settings: --set methods.<method>.<field>=<value>, fields of the method's config "
                 "class (python -m benchmark fields <method>)")
    return "\n".join(lines)


def _grid_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profile", default="default",
                        help=f"profile name ({', '.join(profile_names())}) or a path to a .toml file")
    parser.add_argument("--suites", nargs="+", metavar="SUITE", help="suites instead of the profile's")
    parser.add_argument("--methods", nargs="+", metavar="METHOD", help="methods instead of the profile's")
    parser.add_argument("--seeds", nargs="+", metavar="SEED", help="integer seeds instead of the profile's")
    parser.add_argument("--device", help="torch device of the agents: cpu or cuda (sets run.device)")
    parser.add_argument("--results", type=Path, default=DEFAULT_RESULTS,
                        help="results root; cells go to <results>/<profile>/<suite>/<method>/seed=<n>/")
    parser.add_argument("--import", dest="imports", nargs="+", metavar="MODULE",
                        help="modules to import first, e.g. one that registers your method (run.imports)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a profile field, e.g. run.iterations=3 or methods.mrpl.batch_size=64")


def _run_options(parser: argparse.ArgumentParser) -> None:
    _grid_options(parser)
    parser.add_argument("--backend", default="local", help="serial, local (a process pool; default) or ray")
    parser.add_argument("--workers", type=int, help="parallel cells (default: the number of cores)")
    parser.add_argument("--address", help="Ray cluster to join (--backend ray); default: local Ray")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="python -m benchmark", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    formatter = argparse.RawDescriptionHelpFormatter

    run = commands.add_parser("run", help="run a profile's grid of cells (resumes, skips finished cells)",
                              epilog=_run_fields_epilog(), formatter_class=formatter)
    _run_options(run)

    status = commands.add_parser("status", help="cells done, running, failed and remaining")
    _grid_options(status)

    render = commands.add_parser("render", help="snapshot or video of a policy on a chosen task")
    render.add_argument("--profile", default="default")
    render.add_argument("--results", type=Path, default=DEFAULT_RESULTS)
    render.add_argument("--suite", default="sim")
    render.add_argument("--method", default="mrpl")
    render.add_argument("--seed", default="0", help="run seed of the trained model")
    render.add_argument("--task", default=None, help="test task id or label (default: the first test task)")
    render.add_argument("--trial", type=int, default=0, help="adaptation trial to show (0 = the zero-trial)")
    render.add_argument("--device", default="cpu")
    render.add_argument("--out", type=Path, required=True, help="a .png (snapshot) or .mp4/.gif (video) file")

    for name, text in (("figures", "all figures, tables and the claims report from the results"),
                       ("table", "Table I (CSV, Markdown, LaTeX) from the results")):
        sub = commands.add_parser(name, help=text)
        sub.add_argument("--results", type=Path, default=DEFAULT_RESULTS)
        sub.add_argument("--profile", default=None, help="profile folder to read (default: the only one)")
        sub.add_argument("--out", type=Path, default=DEFAULT_FIGURES)

    reproduce = commands.add_parser("reproduce", help="run a profile, then the figures, tables and claims",
                                    epilog=_run_fields_epilog(), formatter_class=formatter)
    _run_options(reproduce)
    reproduce.add_argument("--out", type=Path, default=DEFAULT_FIGURES)

    fields = commands.add_parser("fields", help="the settings of the run or of a method, with their help")
    fields.add_argument("method", nargs="?", help="a method name (default: the run settings)")
    return parser


def parse_seeds(values: Sequence[str] | None) -> tuple[int, ...] | None:
    if values is None:
        return None
    seeds = []
    for value in values:
        try:
            seeds.append(int(value, 10))
        except ValueError:
            raise ConfigError(f"seeds must be integers, got {value!r}") from None
    return tuple(seeds)


def _profile(args: argparse.Namespace):
    return load_profile(args.profile, args.overrides, suites=tuple(args.suites) if args.suites else None,
                        methods=tuple(args.methods) if args.methods else None, seeds=parse_seeds(args.seeds),
                        device=args.device, imports=tuple(args.imports) if args.imports else None)


# ---------------------------------------------------------------------------------------------
# Commands


def cmd_run(args: argparse.Namespace) -> int:
    """Plan the grid (every check before any write), run it on the backend, summarise failures."""
    from benchmark.backends import execute, make_backend
    from benchmark.grid import plan
    from benchmark.progress import Display

    profile = _profile(args)
    specs = plan(profile, args.results)
    if profile.run.device.startswith("cuda") and not args.address:
        import torch

        if not torch.cuda.is_available():
            raise ConfigError(f"run.device={profile.run.device}, but torch finds no CUDA device here")
    backend = make_backend(args.backend, args.workers, args.address)
    started = time.time()
    try:
        with Display(specs) as display:
            failures = execute(specs, backend, display)
    finally:
        backend.close()
    done = len(specs) - len(failures)
    print(f"{done} of {len(specs)} cells complete in {args.results / profile.name} "
          f"({time.time() - started:.1f} s)", file=sys.stderr)
    if failures:
        print(f"{len(failures)} cell(s) failed:", file=sys.stderr)
        for failure in failures:
            print(f"  {failure.cell}: {failure.error}", file=sys.stderr)
        return 1
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    """Each cell of the grid: done (and how long it took), running (for how long), failed, remaining."""
    from benchmark.grid import plan
    from benchmark.progress import format_duration

    profile = _profile(args)
    specs = plan(profile, args.results, check_disk=False)
    counts = {"done": 0, "running": 0, "failed": 0, "remaining": 0}
    now = time.time()
    for spec in specs:
        state = store.inspect_cell(spec.folder)
        info = store.read_progress(Path(spec.profile_dir), spec.cell)
        if state.state == "done":
            kind, detail = "done", ""
            try:
                wall = json.loads((spec.folder / store.MANIFEST).read_text())["wall_s"]
                detail = f"took {format_duration(wall)}"
            except (OSError, ValueError, KeyError, TypeError):
                pass
        elif info and info.get("state") == "running" and _alive(info):
            kind = "running"
            detail = f"{info.get('phase', '')} elapsed {format_duration(now - info.get('started', now))}"
            if info.get("phase") == "train":
                detail += f" iteration {info.get('iteration')}/{info.get('iterations')}"
        elif info and info.get("state") == "failed":
            kind, detail = "failed", info.get("error", "")
        else:
            kind = "remaining"
            detail = state.reason if state.state in ("partial", "corrupt") else ""
            if state.checkpoint_iteration is not None:
                detail += f" (checkpoint at iteration {state.checkpoint_iteration})"
        counts[kind] += 1
        print(f"{kind:9s} {spec.cell}  {detail}".rstrip())
    print(", ".join(f"{n} {k}" for k, n in counts.items()) + f" of {len(specs)} cells "
          f"in {args.results / profile.name}")
    return 0


def _alive(info: dict) -> bool:
    """Whether the process named in a progress file still runs (unknowable on another host)."""
    if info.get("host") != socket.gethostname():
        return time.time() - info.get("updated", 0) < 3600
    try:
        os.kill(int(info.get("pid", -1)), 0)
    except (OSError, ValueError):
        return False
    return True


def cmd_render(args: argparse.Namespace) -> int:
    from benchmark.render import render_policy

    seed = parse_seeds([args.seed])[0]
    path = render_policy(args.results, args.profile, args.suite, args.method, seed, args.task, args.trial,
                         args.out, args.device)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _generate(results: Path, profile: str | None, out: Path, only_table: bool = False) -> int:
    """Figures, tables and claims (or Table I only) from a results folder, by ``benchmark.analysis``."""
    try:
        from benchmark import analysis
    except ImportError as err:
        raise ConfigError(f"the analysis (benchmark.analysis) is not available: {err}") from None
    if not Path(results).is_dir():
        raise ConfigError(f"no results folder {results}")
    out = Path(out)
    if only_table:
        from benchmark.analysis import table

        out.mkdir(parents=True, exist_ok=True)
        _, paths = table.write(analysis.load_results(Path(results), profile), out)
    else:
        paths = analysis.generate_all(Path(results), out, profile)
    print(f"wrote {len(paths)} files to {out}", file=sys.stderr)
    return 0


def cmd_figures(args: argparse.Namespace) -> int:
    return _generate(args.results, args.profile, args.out)


def cmd_table(args: argparse.Namespace) -> int:
    return _generate(args.results, args.profile, args.out, only_table=True)


def cmd_reproduce(args: argparse.Namespace) -> int:
    profile = _profile(args)  # checked before the (long) run starts
    code = cmd_run(args)
    if code:
        return code
    return _generate(args.results, profile.name, args.out)


def cmd_fields(args: argparse.Namespace) -> int:
    if args.method is None:
        cls, prefix = RunConfig, "run"
    else:
        from agents import registry

        if args.method not in registry.names():
            raise ConfigError(f"unknown method {args.method!r} (known: {', '.join(registry.names())})")
        cls, prefix = registry.config_class(args.method), f"methods.{args.method}"
    import dataclasses

    if cls is None or not dataclasses.fields(cls):
        print(f"{args.method} has no settings")
        return 0

    defaults = {f.name: f.default if f.default is not dataclasses.MISSING else f.default_factory()
                for f in dataclasses.fields(cls)}
    for name, text in field_help(cls).items():
        print(f"{prefix}.{name} = {defaults[name]!r}\n    {text}")
    return 0


COMMANDS = {"run": cmd_run, "status": cmd_status, "render": cmd_render, "figures": cmd_figures,
            "table": cmd_table, "reproduce": cmd_reproduce, "fields": cmd_fields}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except (ValueError, KeyError) as err:  # ConfigError and StoreError are ValueErrors
        message = err.args[0] if err.args else repr(err)
        print(f"error: {message}".splitlines()[0], file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
