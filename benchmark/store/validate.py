"""The one validator of the results CSVs (train.csv, adapt.csv), for the store and the analysis.

A CSV is usable when it is readable text that ends with a newline (the store ends every file with
one: without it, the file was cut off), has the header of its kind (``layout.CSV_COLUMNS``), and
every row has one field per column, a name in each text column and a number in each numeric
column, empty only where the layout allows it (``layout.MAY_BE_EMPTY``). The store's inspection of
a cell and the analysis's reading of it both ask this module, so that no file passes one and fails
the other. Fields are split on commas, the inverse of ``files.csv_bytes`` (which refuses a field
with a separator in it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from benchmark.store.layout import CSV_COLUMNS, MAY_BE_EMPTY, TEXT_COLUMNS, StoreError


class CsvProblem(StoreError):
    """Why a results CSV is unusable, in one line that starts with the file's name."""


def read_rows(
    path: Path, columns: Sequence[str] | None = None, *, nan_is_missing: bool = False
) -> list[list[str]]:
    """The rows (without the header) of the CSV at ``path``, as text; raises :class:`CsvProblem`.

    ``columns`` defaults to those of the file's kind (by its name). ``nan_is_missing`` refuses a
    ``nan`` number too, for readers that aggregate (the analysis): the store writes NaN as
    ``nan``, a number the cell computed, so the store's own inspection accepts it.
    """
    path = Path(path)
    columns = tuple(CSV_COLUMNS[path.name] if columns is None else columns)
    name = path.name
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise CsvProblem(f"{name} unreadable: {err}") from None
    if not text.endswith("\n"):
        raise CsvProblem(f"{name} is truncated (empty or no final newline)")
    lines = text.splitlines()
    header = lines[0].split(",")
    if tuple(header) != columns:
        raise CsvProblem(f"{name} has a wrong header: columns {header}, expected {list(columns)}")
    empty_ok = MAY_BE_EMPTY.get(columns, {})
    metric_at = columns.index("metric") if "metric" in columns else None
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        if len(fields) != len(columns):
            raise CsvProblem(f"{name} line {number} has {len(fields)} fields, expected {len(columns)}")
        for column, value in zip(columns, fields, strict=True):
            if value == "":
                if column in empty_ok and (
                    empty_ok[column] is None
                    or (metric_at is not None and fields[metric_at] == empty_ok[column])
                ):
                    continue
                raise CsvProblem(f"{name} line {number} has a missing {column!r}")
            if column in TEXT_COLUMNS:
                continue
            try:
                number_read = float(value)
            except ValueError:
                raise CsvProblem(f"{name} line {number} has a non-numeric {column!r}: {value!r}") from None
            if nan_is_missing and math.isnan(number_read):
                raise CsvProblem(f"{name} line {number} has a NaN {column!r}")
        rows.append(fields)
    return rows


def check_csv(path: Path, columns: Sequence[str] | None = None) -> str | None:
    """Why the CSV at ``path`` is unusable (see :func:`read_rows`), or None if it is fine."""
    try:
        read_rows(path, columns)
    except CsvProblem as problem:
        return str(problem)
    return None
