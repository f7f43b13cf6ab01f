"""``python -m benchmark``: run, status, render, evaluate, figures, table, reproduce, fields.

Also installed as ``mrpl-bench``. Every mistake on the command line, in a profile or in the
results folder ends in one line on stderr that names it and exit status 2, before anything is
written; any other error is a bug, shown with its traceback (:func:`main`).

Where outputs go, and which results are read: ``run`` writes to ``<results>/<profile>/`` and notes
there (``<results>/.last-run``) which profile it ran. ``figures`` and ``table`` read one profile
folder: ``--profile`` names it; without it, the only one under ``--results``, else the one last run
into ``--results``. They write beside what they read, into ``<results>/<profile>/figures/``, so
that no command overwrites committed files unless asked: ``--out paper_figures`` regenerates the
committed figures. ``status`` and ``render`` default to the profile last run into ``--results``
too (else ``default``), like ``run``'s own default. These rules are the store's
(``benchmark.store.profiles``), which the analysis and the tools resolve through too.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from benchmark import store
from benchmark.config import (
    ConfigError,
    Profile,
    RunConfig,
    check_task_counts,
    field_help,
    load_profile,
    method_config,
    profile_names,
)
from benchmark.errors import UserError
from benchmark.torch_first import load_torch_before_mujoco
from tasks.runtime import DEFAULT_RUNTIME

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; inherited by spawned workers

DEFAULT_RESULTS = Path("results")
DEFAULT_PROFILE = "default"
FIGURES_FOLDER = "figures"
"""Default output folder of ``figures``, ``table`` and ``reproduce``, inside the profile folder read."""


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line (no usage block) and exit with status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"error: {message}\n")


def _run_fields_epilog() -> str:
    lines = ["run settings (profile [run] table, or --set run.<field>=<value>):"]
    for name, text in field_help(RunConfig).items():
        lines.append(f"  run.{name}: {text}")
    lines.append(
        "method settings: --set methods.<method>.<field>=<value>, fields of the method's config "
        "class (python -m benchmark fields <method> --profile <profile>)"
    )
    return "\n".join(lines)


def _import_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--import",
        dest="imports",
        nargs="+",
        metavar="MODULE",
        help="modules to import first, e.g. one that registers your method (run.imports)",
    )


def _set_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a profile field, e.g. run.iterations=3 or methods.mrpl.batch_size=64",
    )


def _grid_options(parser: argparse.ArgumentParser, profile_default: str | None = DEFAULT_PROFILE) -> None:
    known = ", ".join(profile_names())
    text = f"profile name ({known}) or a path to a .toml file"
    if profile_default is None:
        text += f" (default: the profile last run into --results, else {DEFAULT_PROFILE})"
    parser.add_argument("--profile", default=profile_default, help=text)
    parser.add_argument("--suites", nargs="+", metavar="SUITE", help="suites instead of the profile's")
    parser.add_argument("--methods", nargs="+", metavar="METHOD", help="methods instead of the profile's")
    parser.add_argument("--seeds", nargs="+", metavar="SEED", help="integer seeds instead of the profile's")
    parser.add_argument("--device", help="torch device of the agents: cpu or cuda (sets run.device)")
    parser.add_argument(
        "--results",
        type=Path,
        default=DEFAULT_RESULTS,
        help="results root; cells go to <results>/<profile>/<suite>/<method>/seed=<n>/",
    )
    _import_option(parser)
    _set_option(parser)


def _run_options(parser: argparse.ArgumentParser) -> None:
    from benchmark.backends import CONNECT_TIMEOUT

    _grid_options(parser)
    parser.add_argument("--backend", default="local", help="serial, local (a process pool; default) or ray")
    parser.add_argument(
        "--workers", type=int, help="parallel cells of the local backend or a local Ray (default: the cores)"
    )
    parser.add_argument("--address", help="Ray cluster to join (--backend ray); default: local Ray")
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=CONNECT_TIMEOUT,
        metavar="SECONDS",
        help=f"give up joining the Ray cluster at --address after this long (default {CONNECT_TIMEOUT:g})",
    )


def _output_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"output folder (default: <results>/<profile>/{FIGURES_FOLDER}; "
        f"--out paper_figures regenerates the committed figures)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="python -m benchmark", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    formatter = argparse.RawDescriptionHelpFormatter

    run = commands.add_parser(
        "run",
        help="run a profile's grid of cells (resumes, skips finished cells)",
        epilog=_run_fields_epilog(),
        formatter_class=formatter,
    )
    _run_options(run)

    status = commands.add_parser("status", help="cells done, running, failed and remaining")
    _grid_options(status, profile_default=None)

    render = commands.add_parser("render", help="snapshot, strip of frames or video of a policy on a task")
    render.add_argument(
        "--profile",
        default=None,
        help=f"profile folder (default: the profile last run into --results, else {DEFAULT_PROFILE})",
    )
    render.add_argument("--results", type=Path, default=DEFAULT_RESULTS)
    render.add_argument("--suite", default="sim")
    render.add_argument("--method", default="mrpl")
    render.add_argument("--seed", default="0", help="run seed of the trained model")
    render.add_argument("--task", default=None, help="test task id or label (default: the first test task)")
    render.add_argument("--trial", type=int, default=0, help="adaptation trial to show (0 = the zero-trial)")
    render.add_argument("--device", default=DEFAULT_RUNTIME.device)
    render.add_argument(
        "--frames",
        default=None,
        metavar="start|end|strip",
        help="what a .png shows: the episode's start, its end (default) or a strip of frames",
    )
    render.add_argument(
        "--strip-count",
        type=int,
        default=6,
        metavar="N",
        help="frames in a --frames strip, spread evenly from start to end (default 6)",
    )
    render.add_argument("--out", type=Path, required=True, help="a .png (picture) or .mp4/.gif (video) file")

    for name, text in (
        ("figures", "all figures, tables and the claims report from the results"),
        ("table", "Table I (CSV, Markdown, LaTeX) from the results"),
    ):
        sub = commands.add_parser(name, help=text)
        sub.add_argument("--results", type=Path, default=DEFAULT_RESULTS)
        sub.add_argument(
            "--profile",
            default=None,
            help="profile folder to read, by name or path below --results (default: the only "
            "one, else the one last run into --results)",
        )
        _output_options(sub)
        _import_option(sub)

    reproduce = commands.add_parser(
        "reproduce",
        help="run a profile, then the figures, tables and claims",
        epilog=_run_fields_epilog(),
        formatter_class=formatter,
    )
    _run_options(reproduce)
    _output_options(reproduce)

    fields = commands.add_parser("fields", help="the settings of the run or of a method, with their help")
    fields.add_argument("method", nargs="?", help="a method name (default: the run settings)")
    fields.add_argument(
        "--profile",
        default=DEFAULT_PROFILE,
        help=f"show this profile's values, as run --profile uses them (default "
        f"{DEFAULT_PROFILE}); '# default' marks the built-in default where it differs",
    )
    _import_option(fields)
    _set_option(fields)

    evaluate = commands.add_parser(
        "evaluate", help="zero-shot score of a plain policy (no agent) on every task of a suite"
    )
    evaluate.add_argument(
        "--policy",
        required=True,
        metavar="MODULE:NAME",
        help="a tasks.policy.Policy class or factory, called without arguments "
        "(e.g. tasks.controllers:HandEngineeredPolicy)",
    )
    evaluate.add_argument("--suite", default="sim", help="suite name (tasks.suites)")
    evaluate.add_argument("--split", default="test", help="split: train or test (pegs14: test)")
    evaluate.add_argument("--episodes", type=int, default=5, help="episodes per task")
    evaluate.add_argument("--seed", type=int, default=0, help="seed of the episodes' resets")
    evaluate.add_argument("--task-seed", type=int, default=0, help="seed that draws the suite's tasks")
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


def _profile_source(args: argparse.Namespace) -> str:
    """The profile a command loads: ``--profile``, else the one last run into ``--results``."""
    return store.profile_or_last_run(args.results, args.profile, DEFAULT_PROFILE)


def _profile(args: argparse.Namespace) -> Profile:
    return load_profile(
        _profile_source(args),
        args.overrides,
        suites=tuple(args.suites) if args.suites else None,
        methods=tuple(args.methods) if args.methods else None,
        seeds=parse_seeds(args.seeds),
        device=args.device,
        imports=tuple(args.imports) if args.imports else None,
    )


def _plan(profile: Profile, results: Path, check_disk: bool = True):
    """The grid's cells, every name, config and task count checked; nothing is written."""
    from benchmark.grid import plan

    specs = plan(profile, results, check_disk=check_disk)
    check_task_counts(profile.run)
    return specs


def _import(modules: Sequence[str] | None) -> None:
    from benchmark.cell import import_modules

    try:
        import_modules(tuple(modules or ()))
    except ValueError as err:  # the user's module failed to import: their input, one line
        raise ConfigError(str(err)) from None


# ---------------------------------------------------------------------------------------------
# run, reproduce


class RunStopped(BaseException):
    """A signal (SIGTERM: ``kill``, a scheduler's timeout) asked the run to stop.

    A ``BaseException``, like ``KeyboardInterrupt`` (SIGINT), so that no ``except Exception``
    on the way (a cell's failure handling in the serial backend) mistakes it for a failed cell.
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def _stop_on_sigterm() -> Iterator[None]:
    """Turn SIGTERM into :class:`RunStopped` in the main thread while a run executes (left alone
    elsewhere: signal handlers can only be set there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: Any) -> None:
        raise RunStopped(signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _report(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def cmd_run(args: argparse.Namespace) -> int:
    """Check everything (settings, backend options, the results folder, its lock), then run the grid.

    SIGTERM and SIGINT stop the workers (none outlives the run) and end the run with one line:
    the finished cells are intact and the rerun resumes the others from their checkpoints.
    """
    from benchmark.backends import check_options, execute, make_backend
    from benchmark.progress import Display

    check_options(args.backend, args.workers, args.address, args.connect_timeout)
    profile = _profile(args)
    specs = _plan(profile, args.results)
    if profile.run.device.startswith("cuda") and not args.address:
        import torch

        if not torch.cuda.is_available():
            raise ConfigError(f"run.device={profile.run.device}, but torch finds no CUDA device here")
    profile_dir = args.results / profile.name
    store.check_writable(profile_dir)
    # the backend first: joining a Ray cluster may fail, and then nothing (no lock) is written
    backend = make_backend(args.backend, args.workers, args.address, args.connect_timeout)
    try:
        with store.run_lock(profile_dir, _report):
            started = time.time()
            try:
                with _stop_on_sigterm():
                    store.record_last_run(args.results, profile.name, _profile_source(args))
                    with Display(specs) as display:
                        failures = execute(specs, backend, display)
            except (KeyboardInterrupt, RunStopped) as stop:
                signum = stop.signum if isinstance(stop, RunStopped) else signal.SIGINT
                backend.abort()  # before the lock is released: no worker races the rerun
                done = sum(store.inspect_cell(spec.folder).state == "done" for spec in specs)
                print(
                    f"error: run stopped by {signal.Signals(signum).name}: its workers are stopped, "
                    f"the {done} finished cell(s) of {len(specs)} in {profile_dir} are intact; rerun "
                    f"the same command to resume",
                    file=sys.stderr,
                )
                return 128 + signum
    finally:
        backend.close()
    done = sum(store.inspect_cell(spec.folder).state == "done" for spec in specs)
    print(
        f"{done} of {len(specs)} cells complete in {profile_dir} ({time.time() - started:.1f} s)",
        file=sys.stderr,
    )
    stopped = next((f for f in failures if f.fatal), None)
    others = [f for f in failures if not f.fatal]
    if others:
        print(f"{len(others)} cell(s) failed:", file=sys.stderr)
        for failure in others:
            print(f"  {failure.cell}: {failure.error}", file=sys.stderr)
    if stopped is not None:
        print(
            f"error: run stopped: cell {stopped.cell} could not write its results ({stopped.error}); "
            f"the {done} finished cell(s) are intact: free the disk and rerun the same command to resume",
            file=sys.stderr,
        )
    return 1 if failures else 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    profile = _profile(args)  # checked before the (long) run starts
    out = args.out
    if out is not None:
        store.check_writable(out, "figures")
    code = cmd_run(args)
    if code:
        return code
    return _generate(args.results / profile.name, None, out)


# ---------------------------------------------------------------------------------------------
# status


def cmd_status(args: argparse.Namespace) -> int:
    """The state of every cell of the grid ``run`` would compute; a finished cell of another config
    (which ``run`` refuses) says so. A folder that holds no results is an error, not "0 done"."""
    from benchmark.progress import print_status

    profile = _profile(args)
    profile_dir = args.results / profile.name
    specs = _plan(profile, args.results, check_disk=False)
    if not store.holds_cells(profile_dir):
        raise store.StoreError(
            f"no results in {profile_dir}: nothing has been run into it (check --results and "
            f"--profile, or start it with python -m benchmark run)"
        )
    return print_status(specs, profile_dir)


# ---------------------------------------------------------------------------------------------
# render


def cmd_render(args: argparse.Namespace) -> int:
    from benchmark.render import render_policy
    from tasks import suites

    seed = parse_seeds([args.seed])[0]
    if args.suite not in suites.names():
        raise ConfigError(f"unknown suite {args.suite!r} (known: {', '.join(suites.names())})")
    profile = store.profile_or_last_run(args.results, args.profile, DEFAULT_PROFILE, "profile")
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


# ---------------------------------------------------------------------------------------------
# figures, table


def check_methods_known(profile_dir: Path) -> None:
    """Refuse results of methods that no imported module registers, once, before drawing anything.

    Unregistered, a user's method would be drawn without what its registration says (the
    demonstration that shifts its curve in Fig. 3, its display name): other figures, not an error.
    """
    from agents import registry

    found = {folder.parent.name for folder in store.finished_cell_folders(profile_dir)}
    unknown = sorted(found - set(registry.names()))
    if unknown:
        raise ConfigError(
            f"the results in {profile_dir} hold method(s) {', '.join(unknown)} that no module "
            f"registers here: pass --import with the module(s) that register them, as the run did"
        )


def _generate(results: Path, profile: str | None, out: Path | None, only_table: bool = False) -> int:
    """Figures, tables and claims (or Table I only) from one verified profile folder."""
    try:
        from benchmark import analysis
        from benchmark.analysis import table
    except ImportError as err:
        raise ConfigError(f"the analysis (benchmark.analysis) is not available: {err}") from None
    from benchmark import outputs

    profile_dir = store.profile_to_read(results, profile, _report)
    out = Path(out) if out is not None else profile_dir / FIGURES_FOLDER
    store.check_writable(out, "figures")
    store.verify_logs(profile_dir)
    check_methods_known(profile_dir)
    if out.is_dir() and any(not p.name.startswith(outputs.STAGING) for p in out.iterdir()):
        problem = outputs.check_set(out)
        if problem:
            print(f"replacing an incomplete set of figures: {problem}", file=sys.stderr)
    with outputs.staged(out, outputs.sources(profile_dir)) as staging:
        if only_table:
            _, paths = table.write(analysis.load_results(profile_dir), staging)
        else:
            paths = analysis.generate_all(profile_dir, staging)
    print(f"wrote {len(paths)} files to {out}", file=sys.stderr)
    return 0


def cmd_figures(args: argparse.Namespace) -> int:
    _import(args.imports)
    return _generate(args.results, args.profile, args.out)


def cmd_table(args: argparse.Namespace) -> int:
    _import(args.imports)
    return _generate(args.results, args.profile, args.out, only_table=True)


# ---------------------------------------------------------------------------------------------
# fields


def toml_value(value: Any) -> str:
    """``value`` as it would be written in a profile or after ``--set`` (TOML syntax)."""
    if value is None:
        return "(none)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _defaults(cls: type) -> dict[str, Any]:
    return {
        f.name: f.default if f.default is not dataclasses.MISSING else f.default_factory()
        for f in dataclasses.fields(cls)
    }


def cmd_fields(args: argparse.Namespace) -> int:
    """Every setting of the run or of a method with the value the profile gives it, and its help."""
    imports = tuple(args.imports) if args.imports else None
    profile = load_profile(args.profile, args.overrides, imports=imports)
    _import(profile.run.imports)
    if args.method is None:
        cls, prefix = RunConfig, "run"
        values = {f.name: getattr(profile.run, f.name) for f in dataclasses.fields(RunConfig)}
    else:
        from agents import registry

        if args.method not in registry.names():
            raise ConfigError(f"unknown method {args.method!r} (known: {', '.join(registry.names())})")
        cls, prefix = registry.config_class(args.method), f"methods.{args.method}"
        if cls is None or not dataclasses.fields(cls):
            print(f"{args.method} has no settings")
            return 0
        values = method_config(profile, args.method)
    defaults = _defaults(cls)
    print(
        f"# {prefix} settings of profile {profile.name} (what run --profile {args.profile} uses); "
        f"'# default' marks the built-in value where the profile sets another"
    )
    for name, text in field_help(cls).items():
        line = f"{prefix}.{name} = {toml_value(values[name])}"
        if toml_value(values[name]) != toml_value(defaults[name]):
            line += f"  # default {toml_value(defaults[name])}"
        print(f"{line}\n    {text}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Score a user's policy with ``tasks.evaluate.evaluate(policy, suite, episodes, seed)``."""
    import importlib

    from tasks import suites
    from tasks.evaluate import evaluate

    module, sep, name = args.policy.partition(":")
    if not sep or not module or not name:
        raise ConfigError(f"--policy must be MODULE:NAME, got {args.policy!r}")
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be a positive integer, got {args.episodes}")
    try:
        suite = suites.load(args.suite, args.split, args.task_seed)
    except KeyError as err:  # an unknown suite or split: the user's input
        raise ConfigError(err.args[0]) from None
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"cannot import --policy {args.policy}: {type(err).__name__}: {err}") from None
    try:
        policy = factory()
    except TypeError as err:
        raise ConfigError(f"--policy {args.policy} must be callable without arguments: {err}") from None
    missing = [name for name in ("reset", "act") if not callable(getattr(policy, name, None))]
    if missing:
        raise ConfigError(
            f"--policy {args.policy} made a {type(policy).__name__}, which has no {' or '.join(missing)}: "
            f"a tasks.policy.Policy has reset(task_ids) and act(obs, step), obs an (N, 3) batch"
        )
    print(evaluate(policy, suite, episodes=args.episodes, seed=args.seed))
    return 0


COMMANDS = {
    "run": cmd_run,
    "evaluate": cmd_evaluate,
    "status": cmd_status,
    "render": cmd_render,
    "figures": cmd_figures,
    "table": cmd_table,
    "reproduce": cmd_reproduce,
    "fields": cmd_fields,
}


BUILDS_AGENTS = ("run", "reproduce", "render", "evaluate")
"""Commands that simulate and build agents (or a user's policy) in this process."""
BUG_NOTICE = (
    "error: this is a bug in the benchmark, not a mistake in your input: please report it "
    "with the traceback above"
)


def main(argv: Sequence[str] | None = None) -> int:
    """The error boundary: a :class:`UserError` is one line and exit 2; any other exception is a
    bug, printed with its traceback and :data:`BUG_NOTICE`, exit 1 (so that no bug hides behind a
    one-line message that reads like the user's mistake)."""
    args = build_parser().parse_args(argv)
    if args.command in BUILDS_AGENTS:
        load_torch_before_mujoco()
    try:
        return COMMANDS[args.command](args)
    except UserError as err:  # ConfigError and StoreError included
        message = err.args[0] if err.args else repr(err)
        print(f"error: {message}".splitlines()[0], file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (``| head``): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as err:  # a disk or path problem that no check could foresee
        where = f" ({err.filename})" if err.filename else ""
        print(f"error: {err.strerror or err}{where}".splitlines()[0], file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted; rerun the same command to resume", file=sys.stderr)
        return 130
    except Exception:  # noqa: BLE001 - the boundary: everything else is a bug, shown in full
        traceback.print_exc()
        print(BUG_NOTICE, file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
