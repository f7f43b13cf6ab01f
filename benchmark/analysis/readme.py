"""Copy generated results into the README, each between its own pair of markers.

The README shows Table I, the noise-reading sensitivity study, the budget report and the side-by-side
of the default and authors' profiles inline, but their numbers must come from the results, never from
typing: ``python -m benchmark.analysis.readme [README.md] [paper_figures]`` replaces each block
between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` with the generated ``NAME.md`` (the
sensitivity and budget files without their own heading) or, for ``SIDE_BY_SIDE``, the table
``benchmark.analysis.side_by_side`` draws from the two folders' CSVs; and
``tests/analysis/test_readme_table.py`` fails when they have drifted apart.
"""

from __future__ import annotations

import sys
from pathlib import Path

from benchmark.store import write_atomic

BLOCKS: tuple[str, ...] = ("verdicts", "table1", "sensitivity", "budgets")
"""The generated files the README embeds, by stem (``paper_figures/<stem>.md``)."""
SIDE_BY_SIDE: tuple[str, ...] = ("side-by-side-verdicts", "side-by-side-zero-trial", "side-by-side-findings")
"""The blocks generated from two figures folders (``paper_figures`` and ``paper_figures/authors``) by
``benchmark.analysis.side_by_side`` (its ``BLOCKS``), not copied from one file."""
BEGIN, END = "<!-- table1:begin -->", "<!-- table1:end -->"
"""Table I's markers (kept as names for callers that embed only it)."""


def markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def embedded(readme_text: str, name: str = "table1") -> str:
    """The text between ``name``'s markers (without them), or a ValueError naming what is missing."""
    begin, end = markers(name)
    if begin not in readme_text or end not in readme_text:
        raise ValueError(f"README has no {begin} ... {end} block")
    return readme_text.split(begin, 1)[1].split(end, 1)[0].strip("\n")


def body(generated: Path, name: str = "table1") -> str:
    """What the README shows of a generated file: all of Table I, the others without their heading."""
    text = generated.read_text(encoding="utf-8").strip()
    if name != "table1" and text.startswith("# "):
        text = text.split("\n", 1)[1].strip() if "\n" in text else ""
    return text


def embed(readme: Path, generated: Path, name: str = "table1") -> bool:
    """Write ``generated`` into ``readme``'s ``name`` block; True when the README changed."""
    return embed_text(readme, body(generated, name), name)


def side_by_side_body(figures: Path, name: str) -> str:
    """A block of ``side_by_side.BLOCKS``, drawn from ``figures`` (and the authors' folder in it)."""
    from benchmark.analysis import side_by_side

    return "\n".join(side_by_side.BLOCKS[name](figures))


def embed_text(readme: Path, generated: str, name: str) -> bool:
    """Write the text ``generated`` into ``readme``'s ``name`` block; True when the README changed."""
    text = readme.read_text(encoding="utf-8")
    embedded(text, name)
    begin, end = markers(name)
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    new = f"{head}{begin}\n{generated}\n{end}{tail}"
    if new == text:
        return False
    write_atomic(readme, new.encode("utf-8"))  # a killed update leaves the old README whole
    return True


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    readme = Path(args[0]) if args else Path("README.md")
    folder = Path(args[1]) if len(args) > 1 else Path("paper_figures")
    try:
        for name in BLOCKS:
            changed = embed(readme, folder / f"{name}.md", name)
            print(f"{readme}: {name} {'updated' if changed else 'already current'}")
        for name in SIDE_BY_SIDE:
            changed = embed_text(readme, side_by_side_body(folder, name), name)
            print(f"{readme}: {name} {'updated' if changed else 'already current'}")
    except (OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
