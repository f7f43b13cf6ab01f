"""The README's inline Table I is the generated one, not a hand-typed or stale copy."""

from pathlib import Path

import pytest

from benchmark.analysis import readme

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", readme.BLOCKS)
def test_readme_blocks_are_the_generated_files(name: str) -> None:
    generated = readme.body(REPO / "paper_figures" / f"{name}.md", name)
    shown = readme.embedded((REPO / "README.md").read_text(encoding="utf-8"), name).strip()
    assert shown == generated, f"README's {name} block differs: run python -m benchmark.analysis.readme"


@pytest.mark.parametrize("name", readme.SIDE_BY_SIDE)
def test_readme_side_by_side_blocks_are_generated(name: str) -> None:
    generated = readme.side_by_side_body(REPO / "paper_figures", name)
    shown = readme.embedded((REPO / "README.md").read_text(encoding="utf-8"), name).strip()
    assert shown == generated, f"README's {name} block differs: run python -m benchmark.analysis.readme"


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
