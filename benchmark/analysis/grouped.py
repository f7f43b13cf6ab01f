"""Group codes and group means of small frames in NumPy, with the bits of pandas' ``groupby().mean()``.

The figures, Table I and the claims build thousands of score matrices, each from a few hundred rows;
a pandas group-by costs milliseconds of fixed overhead per call, most of the figures' time, while
the arithmetic takes microseconds. Here the same results come from NumPy: groups sorted as a sorted
group-by sorts them (a categorical column by its categories' order, anything else by value), rows
whose key is missing dropped, and each mean summed with the compensated (Kahan) summation of
pandas' grouped mean over the group's rows in their order, so every mean has the same bits as
pandas gives (``tests/analysis/test_grouped.py`` checks it against pandas).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def key_codes(column: pd.Series) -> tuple[np.ndarray, list]:
    """Per row, the index of its key among the sorted distinct keys (-1 where the key is missing),
    and those keys as Python values, in the order a sorted group-by lists them (observed only)."""
    if isinstance(column.dtype, pd.CategoricalDtype):
        codes = column.cat.codes.to_numpy()
        used = np.unique(codes[codes >= 0])
        positions = np.full(len(column.cat.categories) + 1, -1, dtype=np.intp)
        positions[used] = np.arange(len(used))
        return positions[codes], column.cat.categories[used].tolist()
    values = column.to_numpy()
    missing = pd.isna(values)
    keys, inverse = np.unique(values[~missing], return_inverse=True)
    codes = np.full(len(values), -1, dtype=np.intp)
    codes[~missing] = inverse
    return codes, keys.tolist()


def joint_codes(columns: Sequence[np.ndarray], sizes: Sequence[int]) -> np.ndarray:
    """One code per row for several key columns' codes, ordered as the tuples of keys sort (-1 where
    any key is missing)."""
    joint = np.zeros(len(columns[0]), dtype=np.intp)
    missing = np.zeros(len(columns[0]), dtype=bool)
    for codes, size in zip(columns, sizes, strict=True):
        joint = joint * size + codes
        missing |= codes < 0
    joint[missing] = -1
    return joint


def group_means(values: np.ndarray, codes: np.ndarray, groups: int) -> np.ndarray:
    """The mean of ``values`` over the rows of each group ``0..groups-1`` (NaN values skipped, NaN
    for a group with none; rows of code -1 left out), summed as pandas' grouped mean sums them."""
    values = np.asarray(values, dtype=np.float64)
    keep = (codes >= 0) & ~np.isnan(values)
    values, codes = values[keep], codes[keep]
    order = np.argsort(codes, kind="stable")
    values, codes = values[order], codes[order]
    counts = np.bincount(codes, minlength=groups)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    total = np.zeros(groups)
    compensation = np.zeros(groups)
    with np.errstate(invalid="ignore"):  # inf - inf: pandas then drops the compensation, as here
        for k in range(int(counts.max(initial=0))):
            have = np.flatnonzero(counts > k)
            y = values[starts[have] + k] - compensation[have]
            t = total[have] + y
            step = t - total[have] - y
            compensation[have] = np.where(np.isnan(step), 0.0, step)
            total[have] = t
    return np.where(counts > 0, total / np.maximum(counts, 1), np.nan)


__all__ = ["group_means", "joint_codes", "key_codes"]
