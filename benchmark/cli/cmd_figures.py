"""``figures`` and ``table``: every figure, table and the claims report (or Table I alone), drawn
from one verified profile folder into a complete set of outputs (``benchmark.runner.outputs``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmark import store
from benchmark.cli.common import import_user_modules, report
from benchmark.cli.parser import FIGURES_FOLDER
from benchmark.config import ConfigError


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


def generate(results: Path, profile: str | None, out: Path | None, only_table: bool = False) -> int:
    """Figures, tables and claims (or Table I only) from one verified profile folder."""
    try:
        from benchmark import analysis
        from benchmark.analysis import table
    except ImportError as err:
        raise ConfigError(f"the analysis (benchmark.analysis) is not available: {err}") from None
    from benchmark.analysis import parallel
    from benchmark.runner import outputs

    parallel.chosen_workers()
    profile_dir = store.profile_to_read(results, profile, report)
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
    import_user_modules(args.imports)
    return generate(args.results, args.profile, args.out)


def cmd_table(args: argparse.Namespace) -> int:
    import_user_modules(args.imports)
    return generate(args.results, args.profile, args.out, only_table=True)
