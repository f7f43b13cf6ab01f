"""Rates and differences as whole percentage points, the same from memory as from a shipped CSV.

Every analysis CSV is written at ``CSV_FLOAT_FORMAT`` (6 significant digits). A value is rounded to
that precision before it is printed, so a table drawn from the frame in memory and one drawn from
the CSV it wrote (the README's side-by-side reads the CSVs) cannot differ by one point on a value
that sits at a half point, as 0.394999... in memory and 0.395 in the file would. The rounding is
done on the decimal digits the CSV holds, halves away from zero (39.5 -> 40, -8.5 -> -9), so a
tie does not depend on how its binary float happens to fall.
"""

from __future__ import annotations

import math
from decimal import ROUND_HALF_UP, Decimal

CSV_FLOAT_FORMAT = "%.6g"
"""The precision of every float an analysis CSV holds."""


def percent(value: float, signed: bool = False) -> str:
    """A rate or a difference of rates in whole points ('37', '+14'); '-' for a missing value."""
    if not math.isfinite(value):
        return "-"
    points = (Decimal(CSV_FLOAT_FORMAT % value) * 100).quantize(Decimal(1), rounding=ROUND_HALF_UP)
    if points == 0:
        points = Decimal(0)  # no '-0'
    return f"{points:+}" if signed else f"{points}"
