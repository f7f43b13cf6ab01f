"""What the README and the docs pages say about each shipped results folder is true of its files.

Each folder of ``FOLDERS`` is read as the runner and ``status`` read it: its cells' ``config.json``
(the reward reading, ``amp_bf16``), their manifests (``precision``), their seeds, and how many of
its profiles' planned cells are done (``benchmark.runner.display.describe_cell``, what ``status``
prints). Then every sentence of the documents (``readme.documents``) that names a folder is held to
those facts: a reward reading it names, a seed count, "all N cells" or "does not hold every cell",
float32 or bf16. A sentence naming several folders is held for each of them. ``REQUIRED`` makes sure
the documents do state each fact a reader needs, so the check cannot pass by saying nothing.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

from benchmark.analysis import readme

REPO = Path(__file__).resolve().parents[2]
FOLDERS: dict[str, tuple[str, ...]] = {
    "results/reference": ("default",),
    "results/authors": ("authors",),
    "results/studies": ("studies", "termination"),
    "results/long": ("long", "long-authors"),
}
"""Each shipped results folder and the profiles whose cells it holds."""
LEGACY_REWARD = "true-distance"
"""The reading of a cell whose config.json records none (made before the readings existed)."""
REQUIRED = {
    ("results/reference", "reward"),
    ("results/reference", "seeds"),
    ("results/reference", "complete"),
    ("results/reference", "precision"),
    ("results/authors", "reward"),
    ("results/authors", "seeds"),
    ("results/authors", "complete"),
    ("results/studies", "seeds"),
    ("results/studies", "complete"),
    ("results/long", "reward"),
}
"""(folder, fact) pairs the documents must state somewhere."""

FOLDER = re.compile(r"results/(reference|authors|studies|long)(?![\w-])")
READING = re.compile(r"`(estimated|true-distance)`|\b(true-distance)\b|\b(estimated) (?:reading|reward)\b")
RECORDS_NONE = re.compile(r"\brecords? none\b|\bpredates? the readings\b")
NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "ten": 10}
SEEDS = re.compile(r"\b(\d+|one|two|three|four|five|ten) seeds\b", re.IGNORECASE)
INCOMPLETE = re.compile(
    r"does not (?:yet )?hold every cell|not yet complete|\bincomplete\b|holds part of|\bships only\b"
)
COMPLETE = re.compile(r"\ball (\d[\d,]*) (?:of its )?cells\b|\bholds every cell\b|\bis complete\b")
FLOAT32 = re.compile(r"\bfloat32\b")
BF16 = re.compile(r"\bbf16\b|\bbfloat16\b")


@dataclass(frozen=True)
class Facts:
    rewards: frozenset[str | None]
    """Each cell's recorded reading (None: it records none)."""
    seeds: frozenset[int]
    amp_bf16: frozenset[bool]
    """Every ``amp_bf16`` its cells' config.json hold (method and recipe configs)."""
    precisions: frozenset[str]
    """Every ``precision`` its cells' manifests record."""
    done: int
    planned: int

    @property
    def readings(self) -> frozenset[str]:
        return frozenset(r or LEGACY_REWARD for r in self.rewards)

    @property
    def complete(self) -> bool:
        return self.done == self.planned


def _values(tree: object, key: str) -> list:
    if isinstance(tree, dict):
        return [v for k, v in tree.items() if k == key] + [x for v in tree.values() for x in _values(v, key)]
    if isinstance(tree, list):
        return [x for v in tree for x in _values(v, key)]
    return []


@cache
def facts(folder: str) -> Facts:
    """What ``folder``'s files say: read from its cells, and its completeness as ``status`` counts it."""
    from benchmark.cli.common import plan_cells
    from benchmark.config import load_profile
    from benchmark.runner.display import describe_cell

    rewards, seeds, amp, precisions = set(), set(), set(), set()
    for config_path in sorted((REPO / folder).glob("*/*/*/seed=*/config.json")):
        config = json.loads(config_path.read_text())
        rewards.add(config.get("reward"))
        seeds.add(int(config["seed"]))
        amp.update(bool(v) for v in _values(config, "amp_bf16"))
        manifest = config_path.with_name("manifest.json")
        if manifest.is_file():
            precisions.update(_values(json.loads(manifest.read_text()), "precision"))
    done = planned = 0
    now = time.time()
    for profile in FOLDERS[folder]:
        specs = plan_cells(load_profile(profile), REPO / folder, check_disk=False)
        planned += len(specs)
        done += sum(describe_cell(spec, now)[0] == "done" for spec in specs)
    return Facts(frozenset(rewards), frozenset(seeds), frozenset(amp), frozenset(precisions), done, planned)


def sentences(text: str) -> list[str]:
    """The prose of a document as sentences (a table row counts as one); code blocks left out."""
    units, fenced = [], False
    paragraph: list[str] = []
    for line in [*text.split("\n"), ""]:
        if line.startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        if line.startswith("|") or not line.strip() or re.match(r"\s*[-*] ", line):
            units.append(" ".join(paragraph))
            paragraph = []
            if line.startswith("|"):
                units.append(line)
                continue
        paragraph.append(line.strip())
    out = []
    for unit in units:
        out += [s for s in re.split(r"(?<=[.?!])\s+(?=[A-Z`*\[(\"])", unit) if s.strip()]
    return out


def contradictions(text: str, checked: set[tuple[str, str]] | None = None) -> list[str]:
    """Every sentence of ``text`` that says something of a shipped folder its files contradict;
    ``checked`` collects the (folder, fact) pairs a sentence stated."""
    checked = set() if checked is None else checked
    wrong = []
    for sentence in sentences(text):
        folders = sorted({f"results/{m}" for m in FOLDER.findall(sentence)})
        if not folders:
            continue
        for folder in folders:
            wrong += [
                f"{folder}: {problem}: {sentence}"
                for problem in _problems(sentence, folder, folders, checked)
            ]
    return wrong


def _problems(sentence: str, folder: str, folders: list[str], checked: set) -> list[str]:
    known = facts(folder)
    problems = []
    readings = {g for m in READING.findall(sentence) for g in m if g}
    if len(readings) == 1:
        checked.add((folder, "reward"))
        (reading,) = readings
        if known.readings != {reading}:
            problems.append(f"says reward {reading!r}, its cells ran {sorted(known.readings)}")
    if RECORDS_NONE.search(sentence):
        checked.add((folder, "reward"))
        if known.rewards != {None}:
            problems.append("says its config.json record no reward reading; they do")
    if len(folders) > 1:
        return problems
    counts = {m.lower() for m in SEEDS.findall(sentence)}
    if len(counts) == 1:
        checked.add((folder, "seeds"))
        count = NUMBERS.get(*counts, None) or int(*counts)
        if len(known.seeds) != count:
            problems.append(f"says {count} seeds, it holds {len(known.seeds)}")
    if INCOMPLETE.search(sentence):
        checked.add((folder, "complete"))
        if known.complete:
            problems.append(f"says it is incomplete; all {known.done} of its cells are done")
    elif match := COMPLETE.search(sentence):
        checked.add((folder, "complete"))
        if not known.complete:
            problems.append(f"says it is complete; {known.done} of {known.planned} cells are done")
        elif match.group(1) and int(match.group(1).replace(",", "")) != known.done:
            problems.append(f"says {match.group(1)} cells, it holds {known.done}")
    if FLOAT32.search(sentence) and not BF16.search(sentence):
        checked.add((folder, "precision"))
        if True in known.amp_bf16 or known.precisions - {"float32"}:
            problems.append("says float32; some cells ran bf16")
    elif BF16.search(sentence) and not FLOAT32.search(sentence):
        checked.add((folder, "precision"))
        if True not in known.amp_bf16:
            problems.append("says bf16; every cell ran float32")
    return problems


def test_what_the_documents_say_of_each_shipped_folder_is_true() -> None:
    checked: set[tuple[str, str]] = set()
    wrong = []
    for document in readme.documents(REPO):
        wrong += [
            f"{document.relative_to(REPO)}: {w}" for w in contradictions(document.read_text("utf-8"), checked)
        ]
    assert not wrong, "statements the shipped files contradict:\n" + "\n".join(wrong)
    assert REQUIRED <= checked, f"facts no document states: {sorted(REQUIRED - checked)}"


@pytest.mark.parametrize(
    "statement",
    [
        "The shipped `results/reference` and `results/long` predate the readings: they ran the "
        "`true-distance` reward (their `config.json` record none, and the analysis reads them so).",
        '`results/authors/` does not yet hold every cell of its profile (the rows that read "not run").',
        "`results/reference` holds the logs of the default profile, 3 seeds.",
        "`results/authors` ran the `estimated` reward.",
        "`results/reference` was made in bf16 on a CPU with native units.",
    ],
)
def test_a_false_statement_is_caught(statement: str) -> None:
    """The statements this page corrected, and others like them, each fail the check."""
    assert contradictions(f"Some text.\n\n{statement}\n")


def test_the_facts_are_read_from_the_files() -> None:
    reference, authors = facts("results/reference"), facts("results/authors")
    assert reference.rewards == {"estimated"} and authors.rewards == {"true-distance"}
    assert len(reference.seeds) == 5 and len(authors.seeds) == 3
    assert reference.complete and authors.complete
    assert reference.amp_bf16 == {False} and reference.precisions == {"float32"}
