"""The results CSVs' fast check (one pattern over the whole file) says yes only where the
field-by-field check does, and then gives the same rows: ``benchmark.store.validate``.

Mutated copies of real rows (digits, separators, the characters ``str.splitlines`` breaks at, an
empty field) are read both ways; the fast path may refuse a file the check accepts (it then falls
back to the check), never the other way round.
"""

from __future__ import annotations

import random

import pytest

from benchmark.store import ADAPT_COLUMNS, TRAIN_COLUMNS, CsvProblem, validate

ROWS = {
    ADAPT_COLUMNS: [
        "0,S-2,0,0,50,return,-0.8600143807960599",
        "3,S-2,1,2,150,insertion_step,",
        "1,L,0,1,7,success,1.0",
    ],
    TRAIN_COLUMNS: [
        "0,0,mrpl,,loss,1.5e-05",
        "10,2000,mrpl,3,eval_return,-inf",
        "20,4000,pearl,1,eval_success,nan",
    ],
}
ALPHABET = [*"0123456789" * 4, *".,-+eE\n\r x", "nan", "inf", "insertion_step", "\u2028", "\x85", ""]


def _verdict(text: str, columns: tuple[str, ...], nan_is_missing: bool):
    try:
        return validate._checked_rows("x.csv", text, columns, nan_is_missing)
    except CsvProblem as problem:
        return str(problem)


@pytest.mark.parametrize("columns", list(ROWS))
def test_fast_path_accepts_only_what_the_check_accepts(columns: tuple[str, ...]) -> None:
    rng = random.Random(0)
    header = ",".join(columns) + "\n"
    accepted = 0
    for _ in range(2000):
        chars = list("\n".join(rng.choices(ROWS[columns], k=4)) + "\n")
        for _ in range(rng.randint(0, 2)):
            at = rng.randrange(len(chars))
            chars[at] = rng.choice(ALPHABET)
        text = header + "".join(chars)
        for nan_is_missing in (False, True):
            body = validate._plain_body(text, columns, nan_is_missing)
            if body is not None:
                accepted += 1
                rows = [line.split(",") for line in body.split("\n")[:-1]]
                assert _verdict(text, columns, nan_is_missing) == rows, text
    assert accepted > 500  # the fast path is taken for the files the store writes


def test_nan_is_refused_by_the_fast_path_when_missing() -> None:
    text = ",".join(TRAIN_COLUMNS) + "\n" + ROWS[TRAIN_COLUMNS][2] + "\n"
    assert validate._plain_body(text, TRAIN_COLUMNS, False) is not None
    assert validate._plain_body(text, TRAIN_COLUMNS, True) is None
