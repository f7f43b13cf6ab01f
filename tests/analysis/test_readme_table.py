"""The README's and the docs pages' generated blocks are what the generator draws, byte for byte."""

from pathlib import Path

import pytest

from benchmark.analysis import readme

REPO = Path(__file__).resolve().parents[2]
DOCUMENTS = readme.documents(REPO)


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.relative_to(REPO).as_posix())
def test_each_document_is_what_the_generator_writes(document: Path) -> None:
    text = document.read_text(encoding="utf-8")
    assert readme.regenerated(text, REPO / "paper_figures", document) == text, (
        f"{document.relative_to(REPO)} differs from its blocks: run python -m benchmark.analysis.readme"
    )


def test_every_generated_block_is_shown_somewhere() -> None:
    """Table I, the sensitivity study, the budgets, the side-by-side and the front door's tables each
    stand in a document (moving a page must not drop one)."""
    from benchmark.analysis import front_blocks

    shown = {name for document in DOCUMENTS for name in readme.block_names(document.read_text("utf-8"))}
    expected = {*readme.FILE_BLOCKS, *readme.SIDE_BY_SIDE, *front_blocks.BLOCKS} - {"verdicts"}
    # verdicts.md is shown in its numbered-notes form, the headline-verdicts block
    assert expected <= shown, f"blocks no document shows: {sorted(expected - shown)}"


def test_generated_blocks_bring_no_section_headings() -> None:
    """A generated file's own ``##`` headings are pushed down, so they cannot swallow the page's
    sections that follow the block."""
    sensitivity = (REPO / "paper_figures" / "sensitivity.md").read_text(encoding="utf-8")
    assert "\n## " in sensitivity  # the file has its own sections ...
    shown = readme.generate("sensitivity", REPO / "paper_figures")
    assert "\n### Success by adaptation trial" in shown  # ... which the block holds one level down
    for document in DOCUMENTS:
        text = document.read_text(encoding="utf-8")
        for name in readme.block_names(text):
            headings = [
                line for line in readme.embedded(text, name).split("\n") if line.startswith(("# ", "## "))
            ]
            assert not headings, f"{document.name}'s {name} block opens sections: {headings}"


def test_demoted_leaves_code_and_deep_headings() -> None:
    text = "# a\n## b\n```\n# comment\n```\n#### d"
    assert readme.demoted(text) == "### a\n### b\n```\n# comment\n```\n#### d"


def test_embed_replaces_only_the_block(tmp_path: Path) -> None:
    doc = tmp_path / "README.md"
    doc.write_text(f"intro\n{readme.BEGIN}\nold\n{readme.END}\noutro\n", encoding="utf-8")
    table = tmp_path / "t.md"
    table.write_text("| a |\n", encoding="utf-8")
    assert readme.embed(doc, table) is True  # Table I: the whole file
    assert doc.read_text(encoding="utf-8") == f"intro\n{readme.BEGIN}\n| a |\n{readme.END}\noutro\n"
    assert readme.embed(doc, table) is False
    doc.write_text("no markers\n", encoding="utf-8")
    with pytest.raises(ValueError, match="no <!-- table1:begin -->"):
        readme.embed(doc, table)


def test_links_of_a_generated_file_are_rebased_to_the_page() -> None:
    text = "see [budgets.csv](budgets.csv), [x](https://a.b/c) and [y](#here)"
    moved = readme.rebased(text, REPO / "paper_figures", REPO / "docs" / "results.md")
    assert moved == "see [budgets.csv](../paper_figures/budgets.csv), [x](https://a.b/c) and [y](#here)"


def test_an_unknown_block_is_one_clear_error(tmp_path: Path) -> None:
    text = "<!-- no-such-block:begin -->\n<!-- no-such-block:end -->\n"
    with pytest.raises(ValueError, match="no generator for block 'no-such-block'"):
        readme.regenerated(text, REPO / "paper_figures")
