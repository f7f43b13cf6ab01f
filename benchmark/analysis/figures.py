"""Fig. 3, Fig. 4 and Fig. 7 of the paper from the results store, as seaborn figures (PNG and PDF).

Each figure shows what the store holds and says in its caption what is missing, what the shaded
band is (a 95 % t-interval of the mean over seed scores), how many seeds, sessions and tasks it
pools, and which reward reading its cells ran. The same results give byte-identical files: no
timestamps or software versions in the metadata, one bundled font, a fixed bootstrap seed, and no
global pyplot state (each figure is a ``matplotlib.figure.Figure`` of its own, so figures drawn
before cannot leak into it).
"""

from __future__ import annotations

import contextlib
import textwrap
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from benchmark.analysis import paper, roles, suite_roles
from benchmark.analysis.aggregate import adaptation_curves, pooled, training_curves
from benchmark.analysis.frames import Results
from benchmark.analysis.methods import (
    PEGS14,
    color,
    display_name,
    line_style,
    marker,
    sort_methods,
)
from benchmark.analysis.percent import CSV_FLOAT_FORMAT
from benchmark.analysis.stats import BOOTSTRAP_SEED, REPS

PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None, "ModDate": None}
RC = {
    "font.family": "DejaVu Sans",  # ships with matplotlib: the same glyphs on every machine
    "pdf.fonttype": 42,
    "svg.hashsalt": "mrpl-bench",
    "savefig.dpi": 150,
    "figure.dpi": 100,
    "path.simplify": False,
}
BAND = (
    "Lines: mean; shaded: its 95\u00a0% Student t-interval with the trained model as the unit (each seed "
    "scored by its mean over the tasks and its sessions); the CSV beside the figure adds the IQM and its "
    f"seed-bootstrap t-interval ({REPS} replicates, seed {BOOTSTRAP_SEED})"
)


@dataclass(frozen=True)
class Drawn:
    """A written figure: its files, its caption and the methods it expected but did not find."""

    name: str
    paths: list[Path]
    caption: str
    missing: list[str]
    reading: str | None = None
    """The suite of a figure drawn once per reading (Fig. 7's other readings), for its heading."""


@contextlib.contextmanager
def _style():
    with matplotlib.rc_context(RC), sns.axes_style("whitegrid"), sns.plotting_context("paper"):
        yield


def save(fig: Figure, out_dir: Path, stem: str) -> list[Path]:
    """Write ``stem.png`` and ``stem.pdf`` with metadata that does not change between runs."""
    out_dir.mkdir(parents=True, exist_ok=True)
    png, pdf = out_dir / f"{stem}.png", out_dir / f"{stem}.pdf"
    fig.savefig(png, format="png", metadata=PNG_METADATA)
    fig.savefig(pdf, format="pdf", metadata=PDF_METADATA)
    return [png, pdf]


def _draw_curves(ax, curves: pd.DataFrame, statistic: str = "mean", integer_x: bool = True) -> None:
    """One line per method (the point estimate) over its CI band; x is trials unless ``integer_x``."""
    rows = curves[curves["statistic"] == statistic]
    methods = sort_methods(rows["method"].unique())
    with _limits_once(ax, bool(methods)):
        for method in methods:
            _curve(ax, rows[rows["method"] == method].sort_values("x"), method)
    if integer_x:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))


@contextlib.contextmanager
def _limits_once(ax, drawing: bool):
    """Autoscaling paused while ``drawing`` adds the curves, and asked for once after them.

    ``fill_between`` brings the view limits up to date as it adds its band, and with Fig. 7's 14 shared
    panels each band rescaled all 14 (most of the panels' drawing time). The limits autoscaling
    gives depend only on the data limits every artist still updates, so one autoscale after the
    last curve (when the figure is drawn, as before) gives the same limits."""
    scalex, scaley = ax.get_autoscalex_on(), ax.get_autoscaley_on()
    if drawing:
        ax.autoscale(False)
    try:
        yield
    finally:
        if drawing:
            ax.autoscale(scalex, axis="x")
            ax.autoscale(scaley, axis="y")


def _curve(ax, own: pd.DataFrame, method: str) -> None:
    """One method's line over its band."""
    x = own["x"].to_numpy(float)
    few = len(own) <= 30
    _line(
        ax,
        x,
        own["point"].to_numpy(float),
        color=color(method),
        label=display_name(method),
        linestyle=line_style(method),
        marker=marker(method) if few else None,
    )
    ax.fill_between(
        x,
        own["low"].to_numpy(float),
        own["high"].to_numpy(float),
        color=color(method),
        alpha=0.2,
        linewidth=0,
    )


def _line(ax, x: np.ndarray, y: np.ndarray, **style) -> None:
    """The line ``sns.lineplot(x=x, y=y, estimator=None, errorbar=None, markersize=4,
    markeredgewidth=0, **style)`` draws, drawn as it draws it but without its per-call cost (a data
    frame, its plotter and an axes legend per call, most of Fig. 7's time): the points with a
    missing or infinite coordinate dropped, sorted by x then y, one ``Axes.plot`` with its marker
    edge, then the axis labels it sets where none is set yet (its variables' names, shown where the
    axis shows tick labels; every figure here names its own afterwards). The legend it adds is
    replaced by each figure's own (``_legend``) or removed, so it is not drawn here."""
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    order = np.lexsort((y, x))
    ax.plot(x[order], y[order], markersize=4, markeredgewidth=0, markeredgecolor="w", **style)
    if not ax.get_xlabel():
        ax.set_xlabel("x", visible=any(t.get_visible() for t in ax.get_xticklabels()))
    if not ax.get_ylabel():
        ax.set_ylabel("point", visible=any(t.get_visible() for t in ax.get_yticklabels()))


def _no_data(ax, what: str) -> None:
    ax.text(
        0.5,
        0.5,
        "\n".join(textwrap.wrap(f"no results for {what}", 40)),
        ha="center",
        va="center",
        transform=ax.transAxes,
        fontsize=8,
        color="0.4",
    )


def _missing(expected, present) -> list[str]:
    return [m for m in expected if m not in set(present)]


def _missing_text(missing: list[str]) -> str:
    return (
        "Missing (no finished cells): " + ", ".join(display_name(m) for m in missing) + ". "
        if missing
        else ""
    )


def _caption(fig: Figure, text: str, width: int = 150) -> None:
    """The caption inside the image (so it travels with it); constrained layout makes room for it."""
    fig.supxlabel("\n".join(textwrap.wrap(text, width)), x=0.01, ha="left", fontsize=6, linespacing=1.3)


def _legend(ax) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, frameon=True)


def fig3(results: Results, out_dir: Path) -> Drawn:
    """Fig. 3: (a) meta-training curves on the sim test tasks, (b) adaptation curves, shifted by demos."""
    sim = suite_roles.paper_sim()
    train = training_curves(results.train, sim, fig3a_methods(results))
    shown = fig3b_methods(results)
    adapt = adaptation_curves(results.trials, sim, shown, shift=True)
    missing = sorted(
        set(_missing(paper.FIG3A, train["method"])) | set(_missing(paper.FIG3B, adapt["method"])),
        key=lambda m: sort_methods(paper.FIG3B).index(m),
    )
    sim_trials = results.trials[results.trials["suite"] == sim]
    sim_train = results.train[(results.train["suite"] == sim) & results.train["task"].notna()]
    caption = (
        f"Fig. 3 ({sim} suite, profile {results.profile}). (a) Average evaluation return on the test tasks "
        f"against meta-training env steps ({pooled(_eval_frame(sim_train), list(paper.FIG3A))}). "
        f"(b) Return per adaptation trial, each curve shifted right by the demonstrations it used "
        "(MRPL, MRPL-DemoAim, HE-DG and every other method that reads it: 1) "
        f"({pooled(sim_trials, shown)}). "
        f"{BAND}. {results.reward_caption([sim])} {_missing_text(missing)}{_REFERENCE_NOTE}"
    )
    with _style():
        fig = Figure(figsize=(10, 4.2), layout="constrained")
        ax_a, ax_b = fig.subplots(1, 2)
        if train.empty:
            _no_data(ax_a, "meta-training (train.csv of mrpl, mrpl-noresi, maml)")
        _draw_curves(ax_a, train, integer_x=False)
        ax_a.set(
            title="(a) meta-training", xlabel="meta-training env steps", ylabel="average return (test tasks)"
        )
        if adapt.empty:
            _no_data(ax_b, f"adaptation on {sim}")
        _draw_curves(ax_b, adapt)
        ax_b.set(
            title="(b) adaptation", xlabel="episodes of task data (demonstrations + trials)", ylabel="return"
        )
        _legend(ax_a)
        _legend(ax_b)
        _caption(fig, caption)
        paths = save(fig, out_dir, "fig3")
    _write_csv(
        pd.concat([train.assign(panel="a"), adapt.assign(panel="b")], ignore_index=True), out_dir / "fig3.csv"
    )
    return Drawn("fig3", [*paths, out_dir / "fig3.csv"], caption, missing)


_REFERENCE_NOTE = (
    " Dashed, marked [privileged]: reference rows that use simulator knowledge a real robot lacks "
    "(the true task in training; Oracle also at test time)."
)


def fig3a_methods(results: Results) -> list[str]:
    """Fig. 3a's curves: every learned method with meta-training evaluations on sim, and the brackets
    that train a model of their own (one curve per privileged model, drawn dashed)."""
    present = roles.trained_on_suite(results, suite_roles.paper_sim())
    brackets = [m for m in roles.brackets(present) if roles.owns_model(m)]
    return sort_methods(roles.learned(present) + brackets)


def fig3b_methods(results: Results) -> list[str]:
    """Fig. 3b's curves: every learned method, every baseline and the brackets (not their ablations)
    adapting on sim."""
    present = roles.on_suite(results, suite_roles.paper_sim())
    return sort_methods(roles.learned(present) + roles.baselines(present) + roles.brackets(present))


def fig4_methods(results: Results) -> list[str]:
    """Fig. 4's curves: every ablation adapting on sim, the method each ablates, and the other
    learned methods that evaluate that method's trained model (the authors' evaluation path of MRPL)."""
    present = roles.on_suite(results, suite_roles.paper_sim())
    targets = roles.ablated(present)
    shown = set(targets) | set(roles.ablations(present))
    for target in targets:
        shown |= set(roles.same_model(target, present))
    return sort_methods(shown)


def _eval_frame(train: pd.DataFrame) -> pd.DataFrame:
    return train[train["metric"] == "eval_return"]


def fig4(results: Results, out_dir: Path) -> Drawn:
    """Fig. 4: adaptation curves of MRPL and its three ablations on sim (unshifted: trial index)."""
    sim = suite_roles.paper_sim()
    adapt = adaptation_curves(results.trials, sim, fig4_methods(results), shift=False)
    missing = _missing(paper.FIG4, adapt["method"])
    references = [m for m in adapt["method"].unique() if roles.role(m) == "bracket"]
    sim_trials = results.trials[results.trials["suite"] == sim]
    caption = (
        f"Fig. 4 ({sim} suite, profile {results.profile}). Return per adaptation trial of MRPL and its "
        f"ablations; trial 0 is the zero-trial (only the demonstration, if any, precedes it) "
        f"({pooled(sim_trials, list(paper.FIG4))}). {BAND}. {results.reward_caption([sim])} "
        f"{_missing_text(missing)}"
        f"{_REFERENCE_NOTE if references else ''}"
    )
    with _style():
        fig = Figure(figsize=(6, 4.4), layout="constrained")
        ax = fig.subplots()
        if adapt.empty:
            _no_data(ax, f"MRPL or its ablations on {sim}")
        _draw_curves(ax, adapt)
        ax.set(title="ablations", xlabel="adaptation trial", ylabel="return")
        _legend(ax)
        _caption(fig, caption, width=110)
        paths = save(fig, out_dir, "fig4")
    _write_csv(adapt, out_dir / "fig4.csv")
    return Drawn("fig4", [*paths, out_dir / "fig4.csv"], caption, missing)


def fig7_stem(suite: str) -> str:
    """The file stem of Fig. 7 on ``suite``: ``fig7`` on the paper's pegs, ``fig7-<reading>`` on another
    reading of them (``fig7-loosegrasp`` for ``pegs14-loosegrasp``)."""
    base = suite_roles.paper_pegs()
    return "fig7" if suite == base else f"fig7-{suite_roles.short_name(suite, base)}"


def fig7_readings(results: Results) -> list[str]:
    """The readings Fig. 7 is drawn for (``suite_roles.peg_readings``): the paper's always (its panels
    say "not run" when the results lack it), every other one only where the results hold it (the
    `studies` profile's `pegs14-loosegrasp`), so a profile that does not run a reading ships no empty
    figure of it."""
    held = set(results.trials["suite"])
    paper_reading, *others = suite_roles.peg_readings()
    return [paper_reading, *(suite for suite in others if suite in held)]


def fig7(results: Results, out_dir: Path, suite: str | None = None) -> Drawn:
    """Fig. 7 (a pegs suite, the paper's by default): adaptation curves aggregated over the 14 pegs,
    and one small panel per peg."""
    suite = suite or suite_roles.paper_pegs()
    stem = fig7_stem(suite)
    trials = results.trials[results.trials["suite"] == suite]
    present = sort_methods(trials["method"].unique())
    aggregate = adaptation_curves(results.trials, suite, present, shift=True)
    per_peg = []
    for label in [p for p in PEGS14 if p in set(trials["label"])]:
        curves = adaptation_curves(
            trials[trials["label"] == label], suite, present, shift=True, statistics=("mean",)
        )
        per_peg.append(curves.assign(label=label))
    per_peg_frame = pd.concat(per_peg, ignore_index=True) if per_peg else aggregate.assign(label="")
    missing = _missing(paper.FIG7, present)
    pegs_missing = [p for p in PEGS14 if p not in set(trials["label"])]
    caption = (
        f"Fig. 7 ({suite} suite, simulated Table I pegs, {suite_roles.description(suite)}; policy trained on "
        f"{suite_roles.trained_on(suite)} "
        f"without further training; profile {results.profile}). Return per adaptation trial, shifted right "
        "by the demonstrations used; "
        f"left: pooled over pegs ({pooled(trials, present)}); right: one panel per peg. {BAND}. "
        f"{results.reward_caption([suite])} {_missing_text(missing)}"
        + (f"Pegs missing: {', '.join(pegs_missing)}." if pegs_missing and not trials.empty else "")
    )
    with _style():
        fig = Figure(figsize=(15, 5.4), layout="constrained")
        left, right = fig.subfigures(1, 2, width_ratios=(1, 2.8))
        ax = left.subplots()
        if aggregate.empty:
            _no_data(ax, f"{suite} (not run)")
        _draw_curves(ax, aggregate)
        ax.set(
            title=f"{len(per_peg)} of {len(PEGS14)} pegs pooled",
            xlabel="episodes of task data (demonstrations + trials)",
            ylabel="return",
        )
        _legend(ax)
        axes = right.subplots(2, 7, sharex=True, sharey=True).ravel()
        by_peg = dict(tuple(per_peg_frame.groupby("label", sort=False))) if per_peg else {}
        for ax_peg, label in zip(axes, PEGS14, strict=True):
            if label in by_peg:
                _draw_curves(ax_peg, by_peg[label])
            else:
                _no_data(ax_peg, label)
            ax_peg.set_title(label, fontsize=8)
            ax_peg.set(xlabel="", ylabel="")
            if ax_peg.get_legend():
                ax_peg.get_legend().remove()
        right.supxlabel("episodes of task data", fontsize=8)
        right.supylabel("return", fontsize=8)
        _caption(fig, caption, width=260)
        paths = save(fig, out_dir, stem)
    _write_csv(
        pd.concat([aggregate.assign(label="all"), per_peg_frame], ignore_index=True), out_dir / f"{stem}.csv"
    )
    reading = None if suite == suite_roles.paper_pegs() else suite
    return Drawn(stem, [*paths, out_dir / f"{stem}.csv"], caption, missing, reading)


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    """The numbers behind a figure, so a reader can check a curve without re-running the bootstrap."""
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT, lineterminator="\n")
