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

import functools
import math
import re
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
    text = _read_text(path)
    body = _plain_body(text, columns, nan_is_missing)
    if body is not None:
        return [line.split(",") for line in body.split("\n")[:-1]]
    return _checked_rows(path.name, text, columns, nan_is_missing)


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise CsvProblem(f"{path.name} unreadable: {err}") from None


def _checked_rows(name: str, text: str, columns: tuple[str, ...], nan_is_missing: bool) -> list[list[str]]:
    """The rows of ``text``, checked field by field: the reference reading, which names the first
    problem (the fast path, ``_plain_body``, only ever says yes, and falls back to this)."""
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
    path = Path(path)
    columns = tuple(CSV_COLUMNS[path.name] if columns is None else columns)
    try:
        text = _read_text(path)
        if _plain_body(text, columns, False) is None:
            _checked_rows(path.name, text, columns, False)
    except CsvProblem as problem:
        return str(problem)
    return None


_NUMBER = r"-?+(?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)(?:[eE][+-]?+[0-9]++)?+|-?+inf"
"""Numbers as the store writes them (``repr`` of a float, an integer, ``inf``): a subset of what
``float`` reads, so every field it matches passes the field-by-field check too (the quantifiers are
possessive: a pattern that never backtracks matches the same files, faster, or refuses one more)."""
_NAME = "[^,\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029]++"
"""A non-empty text field holding no comma and none of the characters ``str.splitlines`` breaks at
(so that the lines the fast path splits at newlines are the lines the check reads)."""


def _plain_body(text: str, columns: tuple[str, ...], nan_is_missing: bool) -> str | None:
    """The rows' text of a CSV whose every row matches ``_line_pattern`` (one regular-expression
    match over the whole file), or None, and the caller then checks it field by field.

    Checking each field in Python took most of a figures run's reading of the logs (once for the
    store's check of every finished cell, again for the analysis); the pattern accepts only files
    that check passes, so a file either passes here or gets the check's own verdict and message.
    """
    header = ",".join(columns) + "\n"
    if not text.startswith(header):
        return None
    body = text[len(header) :]
    return body if _line_pattern(columns, nan_is_missing).fullmatch(body) else None


@functools.cache
def _line_pattern(columns: tuple[str, ...], nan_is_missing: bool) -> re.Pattern[str]:
    """Any number of rows (each ending with a newline) of ``columns``: a name in each text column, a
    number in each other one (``nan`` too unless ``nan_is_missing``), empty where ``MAY_BE_EMPTY``
    allows it always, or, for one metric only, where the metric is the column just before."""
    number = _NUMBER if nan_is_missing else f"{_NUMBER}|nan"
    empty_ok = MAY_BE_EMPTY.get(columns, {})
    fields = []
    for at, column in enumerate(columns):
        field = _NAME if column in TEXT_COLUMNS else f"(?:{number})"
        if column in empty_ok and column not in TEXT_COLUMNS:
            metric = empty_ok[column]
            if metric is None:
                field = f"(?:{number})?"
            elif at >= 2 and columns[at - 1] == "metric":
                field = f"(?:{number}|(?<=,{re.escape(metric)},))"
        fields.append(field)
    return re.compile("(?:" + ",".join(fields) + "\n)*+")
