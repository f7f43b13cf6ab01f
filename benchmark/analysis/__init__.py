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

Modules: ``frames`` (store -> tidy frames, the reward reading of each cell), ``logcache`` (the
frames of logs read before, keyed by the logs' hashes), ``grouped`` (group means with pandas' bits,
without its per-call cost), ``parallel`` (the figures, tables and claims drawn side by side),
``stats`` (t-intervals over seed scores, paired where models are shared; a seeded whole-seed
bootstrap for the IQM),
``aggregate`` (score matrices, curves, paired or Welch comparisons), ``gains`` (gain over the start),
``budgets`` (the plateau rule), ``figures``, ``table``, ``sensitivity``, ``claims`` (a package),
``encoder_report`` (the encoder-information figure), ``hero`` (the front-door figure), ``methods``
(names, colours, demonstrations used), ``roles`` (which methods each figure and report shows, by
the role each declares) and ``paper`` (the methods the paper's figures show, for the captions'
missing lists). Same results, same bytes: see ``figures``.
"""

from __future__ import annotations

from pathlib import Path

from benchmark.analysis import budgets, claims, encoder_report, figures, hero, parallel, sensitivity, table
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
    readings = figures.fig7_readings(results)
    parts: dict[str, parallel.Part] = {  # the longest first (measured on the shipped reference)
        **{f"fig7 {suite}": (figures.fig7, (suite,)) for suite in readings},
        "table": (_table, ()),
        "encoder": (encoder_report.figure, ()),
        "fig3": (figures.fig3, ()),
        "claims": (_claims, ()),
        "fig4": (figures.fig4, ()),
        "sensitivity": (_sensitivity, ()),
        "budgets": (budgets.write, ()),
        "hero": (hero.write, ()),
    }
    done = parallel.run((results, out_dir), parts)
    drawn = [done["fig3"], done["fig4"], *(done[f"fig7 {suite}"] for suite in readings)]
    table_text, table_paths = done["table"]
    sensitivity_text, sensitivity_paths = done["sensitivity"]
    index = _write_index(results, out_dir, drawn, table_text, sensitivity_text, bool(done["hero"]))
    paths = (
        [p for d in drawn for p in d.paths]
        + table_paths
        + sensitivity_paths
        + done["budgets"]
        + done["encoder"]
        + done["hero"]
        + done["claims"]
        + [index]
    )
    return paths


def _heading(drawn: figures.Drawn) -> str:
    """'Fig. 7 (pegs14-loosegrasp)' for Fig. 7 drawn on another reading; 'Fig. 3' for fig3."""
    number = drawn.name.removeprefix("fig").partition("-")[0]
    return f"Fig. {number} ({drawn.reading})" if drawn.reading else f"Fig. {number}"


def _table(results: Results, out_dir: Path) -> tuple[str, list[Path]]:
    """Table I's files, and its Markdown for the index."""
    table_i, paths = table.write(results, out_dir)
    return table_i.markdown, paths


def _sensitivity(results: Results, out_dir: Path) -> tuple[str, list[Path]]:
    """The sensitivity study's files, and its text for the index."""
    study, paths = sensitivity.write(results, out_dir)
    return sensitivity.body(study), paths


def _claims(results: Results, out_dir: Path) -> list[Path]:
    claims.write(results, out_dir)
    return [out_dir / name for name in claims.WRITTEN]


def _figure_sections(drawn: list[figures.Drawn]) -> list[str]:
    """``index.md``'s section of each drawn figure: heading, the image, its caption and its files."""
    lines: list[str] = []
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
    return lines


def _table_and_sensitivity_sections(table_text: str, sensitivity_text: str) -> list[str]:
    """``index.md``'s Table I and sensitivity sections, and the link to the budgets."""
    return [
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


_HERO_SECTION = [
    "## Zero-trial success and insertion step",
    "",
    "![zero-trial success and insertion step](hero.png)",
    "",
    "Every method's zero-trial success and insertion step on the paper's suites, with their 95 % "
    "t-intervals over seeds ([PDF](hero.pdf), [numbers](hero.csv)).",
    "",
]
"""``index.md``'s section of the front-door figure."""
_ENCODER_SECTION = [
    "## Encoder information",
    "",
    "![encoder information](encoder_info.png)",
    "",
    "What each task encoder's posterior after the demonstration tells about the goal, against "
    "meta-training env steps ([PDF](encoder_info.pdf), [numbers](encoder_info.csv)).",
    "",
]
"""``index.md``'s last section, the encoder-information figure."""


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
        *_figure_sections(drawn),
        *_table_and_sensitivity_sections(table_text, sensitivity_text),
        *(_HERO_SECTION if with_hero else []),
        *_ENCODER_SECTION,
    ]
    path = out_dir / "index.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
