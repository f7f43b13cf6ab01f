"""A rate prints the same from memory as from the CSV it was written to."""

import io
import math

import pandas as pd

from benchmark.analysis.percent import CSV_FLOAT_FORMAT, percent


def test_a_half_point_prints_the_same_in_memory_and_from_its_csv():
    in_memory = (0.37 + 0.42) / 2 - 1e-12  # 0.39499999999..., a mean of seed scores
    buffer = io.StringIO()
    pd.DataFrame({"gain": [in_memory]}).to_csv(buffer, index=False, float_format=CSV_FLOAT_FORMAT)
    from_csv = float(pd.read_csv(io.StringIO(buffer.getvalue()))["gain"].iloc[0])
    assert from_csv != in_memory
    assert percent(in_memory, signed=True) == percent(from_csv, signed=True) == "+40"
    assert f"{100 * in_memory:+.0f}" == "+39"  # what printing the raw value gave


def test_signs_and_missing_values():
    assert percent(0.137) == "14"
    assert percent(-0.031, signed=True) == "-3"
    assert percent(0.2, signed=True) == "+20"
    assert percent(math.nan) == "-"
    assert percent(math.inf, signed=True) == "-"


def test_halves_round_away_from_zero_whatever_their_binary_float():
    assert [percent(v) for v in (0.395, 0.805, 0.035)] == ["40", "81", "4"]
    assert [percent(v, signed=True) for v in (-0.085, -0.135, 0.655)] == ["-9", "-14", "+66"]
    assert percent(-0.001, signed=True) == "+0"
