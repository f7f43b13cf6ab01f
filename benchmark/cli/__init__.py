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

The package: ``parser`` (every command's options), ``common`` (what the commands share), one module
per command group (``cmd_run``: run, reproduce, status; ``cmd_figures``: figures, table;
``cmd_fields``, ``cmd_render``, ``cmd_evaluate``), and here the error boundary, :func:`main`.
"""

from __future__ import annotations

import os
import sys
import traceback
from collections.abc import Sequence

import tasks  # noqa: F401 - sets MUJOCO_GL=egl (headless rendering) unless chosen; workers inherit it
from benchmark.cli.cmd_evaluate import cmd_evaluate
from benchmark.cli.cmd_fields import cmd_fields
from benchmark.cli.cmd_figures import cmd_figures, cmd_table
from benchmark.cli.cmd_render import cmd_render
from benchmark.cli.cmd_run import cmd_reproduce, cmd_run, cmd_status
from benchmark.cli.parser import build_parser
from benchmark.errors import UserError
from benchmark.runner.torch_first import load_torch_before_mujoco

__all__ = ["BUG_NOTICE", "COMMANDS", "build_parser", "main"]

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
