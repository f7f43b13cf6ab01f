"""Regression gate for pytest-benchmark runs: fail when a benchmark got slower than its baseline.

``python -m tools.bench_gate CURRENT.json [--baseline BASE.json] [--threshold 0.25] [--stat median]``

Timings only compare on the same machine, so the baseline is a run measured there (for example the
base commit's run in the same job, saved as ``.benchmarks/baseline.json``, the default: the file
``baseline.json`` beside CURRENT). Benchmarks are matched by their full test name. A benchmark
regresses when its slowdown (current median / baseline median, or baseline ops / current ops)
exceeds ``1 + threshold``; each regression is one line, and the exit status is 1. Without a
baseline, or with one measured on another machine, the gate says so and exits 0: no evidence is
not a failure. Unreadable input is a one-line error and exit status 2.

Beside the gate it prints the speed ratios of the rates both runs record in ``extra_info``: every
number under a key ending in ``steps_per_s`` (also nested, as ``per_peg.R-0.6.env_steps_per_s`` or
``per_suite.sim.env_steps_per_s``), as current / baseline (> 1: faster). That is how a change of the
physics shows its ratio per suite and per peg (``tests/bench/test_bench_tasks.py``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

STATS = ("median", "ops", "mean", "min")
MACHINE_KEYS = ("node", "processor", "machine", "cpu")


@dataclass(frozen=True)
class Comparison:
    name: str
    baseline: float
    current: float
    slowdown: float


def load(path: Path) -> dict:
    """A pytest-benchmark JSON file, checked to hold a ``benchmarks`` list with stats."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"benchmark file {path} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"benchmark file {path} is not readable JSON ({error})") from None
    if not isinstance(data, dict) or not isinstance(data.get("benchmarks"), list):
        raise ValueError(f"benchmark file {path} has no 'benchmarks' list (not pytest-benchmark JSON)")
    for entry in data["benchmarks"]:
        if (
            not isinstance(entry, dict)
            or "stats" not in entry
            or not ("fullname" in entry or "name" in entry)
        ):
            raise ValueError(f"benchmark file {path} has an entry without a name or stats")
    return data


def values(data: dict, stat: str) -> dict[str, float]:
    """Test name -> the chosen statistic (seconds for times, calls per second for ops)."""
    out = {}
    for entry in data["benchmarks"]:
        name = entry.get("fullname") or entry["name"]
        value = entry["stats"].get(stat)
        if not isinstance(value, int | float) or value <= 0:
            raise ValueError(f"benchmark {name!r} has no positive {stat!r} statistic")
        out[name] = float(value)
    return out


def compare(
    baseline: dict, current: dict, stat: str = "median"
) -> tuple[list[Comparison], list[str], list[str]]:
    """Comparisons of the benchmarks both runs hold, and the names only one of them holds."""
    if stat not in STATS:
        raise ValueError(f"unknown statistic {stat!r}; choose one of {', '.join(STATS)}")
    base, now = values(baseline, stat), values(current, stat)
    out = []
    for name in sorted(set(base) & set(now)):
        slowdown = base[name] / now[name] if stat == "ops" else now[name] / base[name]
        out.append(Comparison(name, base[name], now[name], slowdown))
    return out, sorted(set(base) - set(now)), sorted(set(now) - set(base))


def rates(data: dict) -> dict[str, float]:
    """``test name :: dotted extra_info key`` -> each positive number under a key ending ``steps_per_s``."""
    out: dict[str, float] = {}

    def walk(prefix: str, node: object) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                walk(f"{prefix}.{key}" if prefix else str(key), value)
        elif isinstance(node, int | float) and not isinstance(node, bool) and prefix.endswith("steps_per_s"):
            if node > 0:
                out[prefix] = float(node)

    for entry in data["benchmarks"]:
        name = entry.get("fullname") or entry["name"]
        for key, value in (entry.get("extra_info") or {}).items():
            before = len(out)
            walk(str(key), value)
            for k in list(out)[before:]:
                out[f"{name} :: {k}"] = out.pop(k)
    return out


def rate_ratios(baseline: dict, current: dict) -> list[tuple[str, float, float, float]]:
    """(name, baseline rate, current rate, current / baseline) of the rates both runs hold."""
    base, now = rates(baseline), rates(current)
    return [(k, base[k], now[k], now[k] / base[k]) for k in sorted(set(base) & set(now))]


def machine_difference(baseline: dict, current: dict) -> str | None:
    """Why the two runs are not from the same machine, or None when they are (as far as recorded)."""
    a, b = baseline.get("machine_info") or {}, current.get("machine_info") or {}
    for key in MACHINE_KEYS:
        left, right = a.get(key), b.get(key)
        if key == "cpu":
            left = (left or {}).get("brand_raw") if isinstance(left, dict) else left
            right = (right or {}).get("brand_raw") if isinstance(right, dict) else right
        if left is not None and right is not None and left != right:
            return f"{key} {left!r} vs {right!r}"
    return None


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m tools.bench_gate", description=__doc__.splitlines()[0])
    parser.add_argument("current", type=Path, help="pytest-benchmark JSON of this run")
    parser.add_argument(
        "--baseline",
        type=Path,
        default=None,
        help="pytest-benchmark JSON of the baseline run (default: baseline.json beside CURRENT)",
    )
    parser.add_argument(
        "--threshold",
        type=float,
        default=0.25,
        help="allowed slowdown as a fraction (0.25: fail when 25 %% slower)",
    )
    parser.add_argument("--stat", choices=STATS, default="median", help="statistic to compare")
    parser.add_argument(
        "--write-baseline",
        action="store_true",
        help="store CURRENT as the baseline (after checking it reads) and exit 0",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.threshold < 0:
        print(f"bench_gate: --threshold must be non-negative, got {args.threshold}", file=sys.stderr)
        return 2
    baseline_path = args.baseline or args.current.parent / "baseline.json"
    try:
        current = load(args.current)
        values(current, args.stat)
        if args.write_baseline:
            baseline_path.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(args.current, baseline_path)
            print(f"bench_gate: stored {args.current} as the baseline {baseline_path}")
            return 0
        if not baseline_path.is_file():
            print(f"bench_gate: no baseline at {baseline_path}; skipping the comparison (not a failure)")
            return 0
        baseline = load(baseline_path)
        other = machine_difference(baseline, current)
        if other is not None:
            print(
                f"bench_gate: baseline {baseline_path} was measured on another machine ({other}); "
                "skipping the comparison (not a failure)"
            )
            return 0
        comparisons, dropped, added = compare(baseline, current, args.stat)
    except ValueError as error:
        print(f"bench_gate: {error}", file=sys.stderr)
        return 2
    return _report(baseline, current, comparisons, dropped, added, args)


def _report(baseline: dict, current: dict, comparisons, dropped, added, args) -> int:
    """Print the rates, the regressions past the threshold, the benchmarks dropped and added, and a
    summary; 1 when any regressed."""
    for name, b, c, ratio in rate_ratios(baseline, current):
        print(f"rate {name}: {b:.4g} -> {c:.4g} ({ratio:.2f}x)")
    limit = 1.0 + args.threshold
    regressions = [c for c in comparisons if c.slowdown > limit]
    for c in regressions:
        print(
            f"REGRESSION {c.name}: {args.stat} {c.baseline:.6g} -> {c.current:.6g} "
            f"({c.slowdown:.2f}x slower, limit {limit:.2f}x)"
        )
    for name in dropped:
        print(f"note: {name} is in the baseline but not in this run")
    for name in added:
        print(f"note: {name} is new (no baseline)")
    worst = max((c.slowdown for c in comparisons), default=None)
    summary = f"{len(comparisons)} compared, {len(regressions)} regressed past {limit:.2f}x" + (
        f", worst {worst:.2f}x" if worst is not None else ""
    )
    print(f"bench_gate: {summary}")
    return 1 if regressions else 0


if __name__ == "__main__":
    sys.exit(main())
