"""Copy the generated Table I into the README, between its ``table1`` markers.

The README shows Table I inline, but its numbers must come from the results, never from typing:
``python -m benchmark.analysis.readme [README.md] [paper_figures/table1.md]`` replaces the block
between ``<!-- table1:begin -->`` and ``<!-- table1:end -->`` with the generated file, and
``tests/analysis/test_readme_table.py`` fails when the two have drifted apart.
"""

from __future__ import annotations

import sys
from pathlib import Path

BEGIN, END = "<!-- table1:begin -->", "<!-- table1:end -->"


def embedded(readme_text: str) -> str:
    """The text between the markers (without them), or a ValueError naming what is missing."""
    if BEGIN not in readme_text or END not in readme_text:
        raise ValueError(f"README has no {BEGIN} ... {END} block")
    return readme_text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n")


def embed(readme: Path, table: Path) -> bool:
    """Write ``table`` into ``readme``'s block; True when the README changed."""
    text = readme.read_text(encoding="utf-8")
    embedded(text)
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    new = f"{head}{BEGIN}\n{table.read_text(encoding='utf-8').strip()}\n{END}{tail}"
    if new == text:
        return False
    readme.write_text(new, encoding="utf-8")
    return True


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    readme = Path(args[0]) if args else Path("README.md")
    table = Path(args[1]) if len(args) > 1 else Path("paper_figures/table1.md")
    try:
        changed = embed(readme, table)
    except (OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"{readme}: Table I {'updated' if changed else 'already current'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
