"""The command line's parser: every command's options, and the defaults of where results go."""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmark.config import RunConfig, field_help, profile_names
from tasks.runtime import DEFAULT_RUNTIME

DESCRIPTION = "``python -m benchmark``: run, status, render, evaluate, figures, table, reproduce, fields."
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
    from benchmark.runner.backends import CONNECT_TIMEOUT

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


def _running_parser(commands: argparse._SubParsersAction, name: str, text: str) -> argparse.ArgumentParser:
    """A command that runs cells (``run``, ``reproduce``): the run options, the run fields listed below."""
    parser = commands.add_parser(
        name, help=text, epilog=_run_fields_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    _run_options(parser)
    return parser


def _add_run_and_status(commands: argparse._SubParsersAction) -> None:
    _running_parser(commands, "run", "run a profile's grid of cells (resumes, skips finished cells)")
    status = commands.add_parser("status", help="cells done, running, failed and remaining")
    _grid_options(status, profile_default=None)


def _add_reproduce(commands: argparse._SubParsersAction) -> None:
    reproduce = _running_parser(commands, "reproduce", "run a profile, then the figures, tables and claims")
    _output_options(reproduce)


def _add_render(commands: argparse._SubParsersAction) -> None:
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
    render.add_argument(
        "--beside",
        default=None,
        metavar="METHOD",
        help="also render METHOD's trial on the same reset, as a second strip under the first (.png only)",
    )
    render.add_argument("--out", type=Path, required=True, help="a .png (picture) or .mp4/.gif (video) file")


def _add_figure_commands(commands: argparse._SubParsersAction) -> None:
    """``figures`` and ``table``: drawn from one profile folder of results."""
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


def _add_fields(commands: argparse._SubParsersAction) -> None:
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


def _add_evaluate(commands: argparse._SubParsersAction) -> None:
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


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command, in the order ``--help`` lists them."""
    parser = OneLineParser(prog="python -m benchmark", description=DESCRIPTION)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    _add_run_and_status(commands)
    _add_render(commands)
    _add_figure_commands(commands)
    _add_reproduce(commands)
    _add_fields(commands)
    _add_evaluate(commands)
    return parser
