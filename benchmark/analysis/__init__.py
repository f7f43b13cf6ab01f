"""Analysis of the results store: tidy frames, bootstrap statistics, Fig. 3/4/7, Table I, claims.

Reads results only and never trains. ``generate_all`` is what ``python -m benchmark figures`` calls;
it writes into the output folder:

- ``fig3``, ``fig4``, ``fig7`` (``pegs14``) and, where the results hold it, ``fig7-loosegrasp`` as
  PNG and PDF, with the numbers behind each curve as CSV (mean and IQM per point, their 95 % CIs,
  runs, seeds and tasks pooled);
- ``table1.{csv,md,tex}`` (MRPL and PEARL beside the paper's published Table I and the difference)
  and ``table1_extended.{csv,md,tex}`` (every method);
- ``encoder_info.{png,pdf,csv}`` (what each task encoder knows about the goal during training);
- ``hero.{csv,png,pdf}`` (every method's zero-trial success and insertion step on ``sim`` and
  ``pegs14``: the README's first figure and headline table);
- ``sensitivity.{csv,md,png,pdf}``, ``sensitivity_by_trial.csv`` and ``gains.csv`` (zero-trial
  success under each noise reading; every learned method's gain over its own iteration 0);
- ``claims.md`` (each claim of the paper: verdict, statistic, test, figure), ``verdicts.md`` (the
  count of each verdict and one line per claim, embedded in the README), ``verdicts.csv``,
  ``zero_trial.csv`` and ``zero_trial_against.csv`` (the verdicts per reading, every method's
  zero-trial success with its seed-level interval and its difference from each baseline, which the
  README's side-by-side of two profiles reads) and ``index.md``
  (every figure with its caption, and Table I).

Modules: ``frames`` (store -> tidy frames, the reward reading of each cell), ``stats`` (t-intervals
over seed scores, paired where models are shared; a seeded whole-seed bootstrap for the IQM),
``aggregate`` (score matrices, curves, paired or Welch comparisons), ``gains`` (gain over the start),
``budgets`` (the plateau rule), ``figures``, ``table``, ``sensitivity``, ``claims`` (a package),
``encoder_report`` (the encoder-information figure), ``hero`` (the front-door figure), ``methods``
(names, colours, demonstrations used), ``roles`` (which methods each figure and report shows, by
the role each declares) and ``paper`` (the methods the paper's figures show, for the captions'
missing lists). Same results, same bytes: see ``figures``.
"""

from __future__ import annotations

from pathlib import Path

from benchmark.analysis import budgets, claims, encoder_report, figures, hero, sensitivity, table
from benchmark.analysis.frames import IncompleteCellWarning, Results, load_results

__all__ = ["IncompleteCellWarning", "Results", "generate_all", "load_results"]


def generate_all(results_dir: Path, out_dir: Path, profile: str | None = None) -> list[Path]:
    """Every figure (PNG, PDF and the CSV behind it), Table I and the claims report, into ``out_dir``.

    ``results_dir`` is a profile folder (``results/default``) or a folder holding exactly one (or
    several, with ``profile`` naming the one to read), e.g. ``results/reference``. Unfinished cells
    are skipped with an ``IncompleteCellWarning`` each, and listed in the claims report. Returns the
    written files, in a fixed order.
    """
    results = load_results(Path(results_dir), profile)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    drawn = [figures.fig3(results, out_dir), figures.fig4(results, out_dir)]
    drawn += [figures.fig7(results, out_dir, suite) for suite in figures.fig7_readings(results)]
    table_i, table_paths = table.write(results, out_dir)
    study, sensitivity_paths = sensitivity.write(results, out_dir)
    budget_paths = budgets.write(results, out_dir)
    encoder_paths = encoder_report.figure(results, out_dir)
    hero_paths = hero.write(results, out_dir)
    claims.write(results, out_dir)
    index = _write_index(results, out_dir, drawn, table_i.markdown, sensitivity.body(study), bool(hero_paths))
    paths = (
        [p for d in drawn for p in d.paths]
        + table_paths
        + sensitivity_paths
        + budget_paths
        + encoder_paths
        + hero_paths
        + [out_dir / name for name in claims.WRITTEN]
        + [index]
    )
    return paths


def _heading(drawn: figures.Drawn) -> str:
    """'Fig. 7 (pegs14-loosegrasp)' for Fig. 7 drawn on another reading; 'Fig. 3' for fig3."""
    number = drawn.name.removeprefix("fig").partition("-")[0]
    return f"Fig. {number} ({drawn.reading})" if drawn.reading else f"Fig. {number}"


def _write_index(
    results: Results,
    out_dir: Path,
    drawn: list[figures.Drawn],
    table_text: str,
    sensitivity_text: str,
    with_hero: bool = True,
) -> Path:
    """``index.md``: every figure inline with its caption, Table I (``table_text``, as ``table1.md``),
    the sensitivity study (``sensitivity_text``, ``sensitivity.md`` without its heading), the
    front-door figure where ``with_hero``, and a link to the claims."""
    lines = [
        f"# Figures and tables (profile `{results.profile}`)",
        "",
        "Generated by `python -m benchmark figures`; do not edit by hand. "
        "See [claims.md](claims.md) for which of the paper's claims hold.",
        "",
    ]
    for item in drawn:
        lines += [
            f"## {_heading(item)}",
            "",
            f"![{item.name}]({item.name}.png)",
            "",
            item.caption,
            "",
            f"[PDF]({item.name}.pdf), [numbers]({item.name}.csv)",
            "",
        ]
    lines += [
        "## Table I",
        "",
        table_text,
        "Every method: [table1_extended.md](table1_extended.md) "
        "([CSV](table1_extended.csv), [LaTeX](table1_extended.tex)).",
        "",
        "## Sensitivity to the noise reading",
        "",
        "![sensitivity](sensitivity.png)",
        "",
        sensitivity_text,
        "[PDF](sensitivity.pdf), [numbers](sensitivity.csv)",
        "",
        "Meta-training budgets and whether each curve reached its plateau: [budgets.md](budgets.md).",
        "",
    ]
    if with_hero:
        lines += [
            "## Zero-trial success and insertion step",
            "",
            "![zero-trial success and insertion step](hero.png)",
            "",
            "Every method's zero-trial success and insertion step on the paper's suites, with their 95 % "
            "t-intervals over seeds ([PDF](hero.pdf), [numbers](hero.csv)).",
            "",
        ]
    lines += [
        "## Encoder information",
        "",
        "![encoder information](encoder_info.png)",
        "",
        "What each task encoder's posterior after the demonstration tells about the goal, against "
        "meta-training env steps ([PDF](encoder_info.pdf), [numbers](encoder_info.csv)).",
        "",
    ]
    path = out_dir / "index.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
