"""Copy generated results into the README and the docs pages, each between its own pair of markers.

The README and the pages of ``docs/`` show numbers that must come from the results, never from
typing: ``python -m benchmark.analysis.readme [ROOT] [paper_figures]`` replaces, in every document
under ``ROOT`` (``documents``: the README and every page of ``docs/``), each block between
``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` with what ``generate(NAME, figures)`` draws: a
generated ``NAME.md`` of ``FILE_BLOCKS`` (without its own title), a table of
``benchmark.analysis.side_by_side`` (``SIDE_BY_SIDE``, from the default's and the authors' figures
folders) or one of the front door's tables (``benchmark.analysis.front_blocks``). A generated
block never opens a section of the page it sits in: its headings are pushed down to
``HEADING_FLOOR``. ``tests/analysis/test_readme_table.py`` fails when a document and what this
writes differ by a byte.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from benchmark.store import write_atomic

DOCS = "docs"
"""The folder of the documentation pages, relative to the repository root."""
FILE_BLOCKS: tuple[str, ...] = ("verdicts", "table1", "sensitivity", "budgets")
"""The generated files the documents embed, by stem (``paper_figures/<stem>.md``)."""
BLOCKS = FILE_BLOCKS
"""The former name of ``FILE_BLOCKS``, kept for callers that embed one file."""
SIDE_BY_SIDE: tuple[str, ...] = ("side-by-side-verdicts", "side-by-side-zero-trial", "side-by-side-findings")
"""The blocks generated from two figures folders (``paper_figures`` and ``paper_figures/authors``) by
``benchmark.analysis.side_by_side`` (its ``BLOCKS``), not copied from one file."""
BEGIN, END = "<!-- table1:begin -->", "<!-- table1:end -->"
"""Table I's markers (kept as names for callers that embed only it)."""
HEADING_FLOOR = 3
"""The highest heading level a generated block may hold (``###``): the page's own sections are ``##``."""
MARKER = re.compile(r"<!-- ([a-z0-9-]+):begin -->")
RELATIVE_LINK = re.compile(r"\]\((?![a-z]+:|/|#)([^)\s]+)\)")
"""A Markdown link to a path relative to the page it stands in."""


def documents(root: Path) -> list[Path]:
    """The documents whose blocks are generated: ``README.md`` and every page of ``docs/``."""
    return [Path(root) / "README.md", *sorted((Path(root) / DOCS).glob("*.md"))]


def markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def block_names(text: str) -> list[str]:
    """The names of the generated blocks ``text`` holds, in the order they appear."""
    return MARKER.findall(text)


def embedded(readme_text: str, name: str = "table1") -> str:
    """The text between ``name``'s markers (without them), or a ValueError naming what is missing."""
    begin, end = markers(name)
    if begin not in readme_text or end not in readme_text:
        raise ValueError(f"README has no {begin} ... {end} block")
    return readme_text.split(begin, 1)[1].split(end, 1)[0].strip("\n")


def demoted(text: str, floor: int = HEADING_FLOOR) -> str:
    """``text`` with every Markdown heading outside code fences at level ``floor`` or below."""
    lines, fenced = [], False
    for line in text.split("\n"):
        if line.startswith("```"):
            fenced = not fenced
        match = None if fenced else re.match(r"(#{1,6}) ", line)
        if match and len(match.group(1)) < floor:
            line = "#" * floor + line[len(match.group(1)) :]
        lines.append(line)
    return "\n".join(lines)


def rebased(text: str, source: Path, document: Path) -> str:
    """``text``, written in folder ``source``, with its relative links made relative to ``document``'s
    folder instead (``[budgets.csv](budgets.csv)`` of ``paper_figures/`` read from ``docs/``)."""

    def moved(match: re.Match) -> str:
        target = os.path.relpath(Path(source) / match.group(1), Path(document).parent)
        return f"]({Path(target).as_posix()})"

    return RELATIVE_LINK.sub(moved, text)


def body(generated: Path, name: str = "table1") -> str:
    """What a document shows of a generated file: all of Table I, the others without their title;
    headings pushed down to ``HEADING_FLOOR``."""
    text = generated.read_text(encoding="utf-8").strip()
    if name != "table1" and text.startswith("# "):
        text = text.split("\n", 1)[1].strip() if "\n" in text else ""
    return demoted(text)


def side_by_side_body(figures: Path, name: str) -> str:
    """A block of ``side_by_side.BLOCKS``, drawn from ``figures`` (and the authors' folder in it)."""
    from benchmark.analysis import side_by_side

    return demoted("\n".join(side_by_side.BLOCKS[name](figures)))


def generate(name: str, figures: Path) -> str:
    """The text of block ``name``, drawn from the figures folder ``figures``."""
    from benchmark.analysis import front_blocks

    if name in FILE_BLOCKS:
        return body(Path(figures) / f"{name}.md", name)
    if name in SIDE_BY_SIDE:
        return side_by_side_body(Path(figures), name)
    if name in front_blocks.BLOCKS:
        return demoted("\n".join(front_blocks.BLOCKS[name](Path(figures))))
    known = ", ".join([*FILE_BLOCKS, *SIDE_BY_SIDE, *front_blocks.BLOCKS])
    raise ValueError(f"no generator for block {name!r} (known: {known})")


def filled(text: str, name: str, generated: str) -> str:
    """``text`` with block ``name`` holding ``generated``."""
    embedded(text, name)
    begin, end = markers(name)
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    return f"{head}{begin}\n{generated}\n{end}{tail}"


def regenerated(text: str, figures: Path, document: Path | None = None) -> str:
    """``text`` with every block it holds drawn anew from ``figures``; where ``document`` (the file
    ``text`` is read from) is given, the blocks' relative links are made relative to it."""
    for name in block_names(text):
        block = generate(name, figures)
        if document is not None:
            block = rebased(block, Path(figures), document)
        text = filled(text, name, block)
    return text


def embed_text(readme: Path, generated: str, name: str) -> bool:
    """Write the text ``generated`` into ``readme``'s ``name`` block; True when the file changed."""
    text = readme.read_text(encoding="utf-8")
    new = filled(text, name, generated)
    if new == text:
        return False
    write_atomic(readme, new.encode("utf-8"))  # a killed update leaves the old file whole
    return True


def embed(readme: Path, generated: Path, name: str = "table1") -> bool:
    """Write ``generated`` into ``readme``'s ``name`` block; True when the file changed."""
    return embed_text(readme, body(generated, name), name)


def update(document: Path, figures: Path) -> bool:
    """Redraw every block of ``document`` from ``figures``; True when it changed."""
    text = document.read_text(encoding="utf-8")
    new = regenerated(text, figures, document)
    if new == text:
        return False
    write_atomic(document, new.encode("utf-8"))
    return True


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    root = Path(args[0]) if args else Path(".")
    if root.is_file():  # the former form: a README path
        root = root.parent
    folder = Path(args[1]) if len(args) > 1 else root / "paper_figures"
    try:
        for document in documents(root):
            changed = update(document, folder)
            name = document.relative_to(root).as_posix()
            print(f"{name}: {'updated' if changed else 'already current'}")
    except (OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
