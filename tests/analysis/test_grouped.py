"""The NumPy score matrix gives pandas' group-by numbers bit for bit (``benchmark.analysis.grouped``).

The reference below is the pandas formulation the figures were first drawn with: a sorted group-by
mean unstacked by task. Both are run on frames with the shapes the analysis builds (seeds, sessions,
trials; integer, float and categorical tasks; missing values; an infinite value) and compared
exactly, so a change in the summation order shows up here and not as a figure that moved.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmark.analysis import grouped
from benchmark.analysis.aggregate import score_matrices, score_matrix


def pandas_matrix(frame: pd.DataFrame, value: str, run: tuple[str, ...], task: str):
    keys = [*run, task]
    table = frame.groupby(keys, sort=True)[value].mean().unstack(task)
    runs = [r if isinstance(r, tuple) else (r,) for r in table.index]
    sessions = int(frame.groupby(list(run), sort=True)["session"].nunique().max())
    return table.to_numpy(dtype=float), runs, list(table.columns), sessions


def random_frame(seed: int, task_kind: str) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    seeds, tasks, sessions, trials = rng.integers(2, 6), rng.integers(1, 15), rng.integers(1, 6), 3
    index = pd.MultiIndex.from_product(
        [rng.permutation(seeds) * 7, range(tasks), range(sessions), range(trials)],
        names=["seed", "task", "session", "trial"],
    )
    frame = index.to_frame(index=False).sample(frac=1.0, random_state=seed, ignore_index=True)
    frame["value"] = rng.normal(size=len(frame)) * 10.0 ** rng.integers(-3, 4, size=len(frame))
    frame.loc[rng.random(len(frame)) < 0.1, "value"] = np.nan
    if task_kind == "float":
        frame["task"] = frame["task"] * 0.5
    elif task_kind == "label":
        names = sorted({f"peg-{t:02d}" for t in range(tasks)}, reverse=True)
        frame["task"] = pd.Categorical([names[t] for t in frame["task"]], categories=sorted(names))
    return frame


@pytest.mark.parametrize("task_kind", ["int", "float", "label"])
@pytest.mark.parametrize("seed", range(12))
def test_score_matrix_has_the_bits_of_the_pandas_group_by(seed: int, task_kind: str) -> None:
    frame = random_frame(seed, task_kind)
    values, runs, tasks, sessions = pandas_matrix(frame, "value", ("seed",), "task")
    matrix = score_matrix(frame, "value")
    assert matrix.values.tobytes() == values.tobytes()
    assert (matrix.runs, matrix.tasks, matrix.n_sessions) == (runs, tasks, sessions)
    assert matrix.n_seeds == len(runs)


@pytest.mark.parametrize("task_kind", ["int", "float", "label"])
@pytest.mark.parametrize("seed", range(6))
def test_score_matrices_are_each_groups_score_matrix_bit_for_bit(seed: int, task_kind: str) -> None:
    frame = random_frame(seed, task_kind)
    # trials that lack a seed or a task, and rows without a trial, as the groups of a real frame may
    frame = frame[~((frame["trial"] == 1) & (frame["seed"] == frame["seed"].max()))]
    frame = frame[~((frame["trial"] == 2) & (frame["task"] == sorted(frame["task"].unique())[0]))]
    stray = frame.iloc[:3].assign(trial=np.nan)
    frame = pd.concat([stray, frame.astype({"trial": float})], ignore_index=True)
    got = score_matrices(frame, "value", "trial")
    want = [(key, score_matrix(rows, "value")) for key, rows in frame.groupby("trial", sort=True)]
    assert [key for key, _ in got] == [key for key, _ in want]
    for (_, a), (_, b) in zip(got, want, strict=True):
        assert a.values.tobytes() == b.values.tobytes()
        assert (a.runs, a.tasks, a.n_seeds, a.n_sessions) == (b.runs, b.tasks, b.n_seeds, b.n_sessions)


def test_group_means_sum_as_pandas_does_with_infinities() -> None:
    values = np.array([1e16, 1.0, -1e16, np.inf, 3.0, np.nan, 2.0, -np.inf, np.inf, 0.1, 0.2, 0.3])
    codes = np.array([0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3])
    expected = pd.Series(values).groupby(codes).mean().to_numpy()
    assert grouped.group_means(values, codes, 4).tobytes() == expected.tobytes()


def test_a_run_without_a_task_is_refused() -> None:
    frame = random_frame(0, "int")
    frame = frame[~((frame["seed"] == frame["seed"].min()) & (frame["task"] == 0))]
    with pytest.raises(ValueError, match=r"unbalanced results: run \(0,\) has no rows for task 0"):
        score_matrix(frame, "value")
