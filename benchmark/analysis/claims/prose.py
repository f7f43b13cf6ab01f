"""The reports' prose, kept as documentation: templates in ``benchmark/data/`` (``claims_intro.md``, ...)
whose ``$name`` fields the claims' writer and sections fill in from the results, so no paragraph of
the reports is written in code."""

from __future__ import annotations

import string
from importlib import resources

PROSE = "data"
"""The folder of the ``benchmark`` package that holds the templates (shipped as package data)."""


def prose(template: str, **fields: object) -> list[str]:
    """The lines of prose template ``benchmark/data/<template>`` with its ``$name`` fields filled in."""
    text = resources.files("benchmark").joinpath(f"{PROSE}/{template}").read_text(encoding="utf-8")
    return string.Template(text).substitute({k: str(v) for k, v in fields.items()}).rstrip("\n").split("\n")
