"""The CLI's error boundary: a user's mistake is one line and exit 2, before any work; a bug in our
code keeps its traceback and says it is one (exit 1), instead of passing for the user's mistake."""

from __future__ import annotations

import pytest
from benchmark_helpers import REPO

import agents
from benchmark import cli
from benchmark.cli import main
from benchmark.runner import display

REFERENCE = REPO / "results" / "reference"


def test_an_internal_error_keeps_its_traceback_and_is_called_a_bug(monkeypatch, capsys):
    def broken(*args, **kwargs):
        return {}["phase"]  # an internal KeyError, as a bug in a command would raise

    monkeypatch.setattr(display, "print_status", broken)
    assert main(["status", "--results", str(REFERENCE), "--profile", "default"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):") and "KeyError: 'phase'" in err, err
    assert err.splitlines()[-1] == cli.BUG_NOTICE


def test_status_of_a_folder_without_results_is_an_error_not_zero_done(tmp_path, capsys):
    assert main(["status", "--results", str(tmp_path / "reslts"), "--profile", "smoke"]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"error: no results in {tmp_path / 'reslts' / 'smoke'}: nothing has been run into it "
        f"(check --results and --profile, or start it with python -m benchmark run)\n"
    )
    assert not (tmp_path / "reslts").exists()


def test_an_empty_profile_is_an_error_not_the_built_in_defaults(tmp_path, capsys):
    empty = tmp_path / "mine.toml"
    empty.write_text("# nothing yet\n")
    assert main(["run", "--profile", str(empty), "--results", str(tmp_path / "results")]) == 2
    err = capsys.readouterr().err
    assert err == f"error: profile {empty} is empty: give it a [run] table (see benchmark/profiles/)\n"
    assert not (tmp_path / "results").exists()


def test_table_on_a_fresh_clones_results_names_the_profile_folder_it_reads(tmp_path, capsys):
    """A fresh clone's results/reference holds only default, which status (default profile:
    results/default) does not read: table and figures say which folder they chose; and results/
    itself, which also holds the long runs, is refused in one line naming every profile there."""
    assert main(["table", "--results", str(REFERENCE), "--out", str(tmp_path)]) == 0
    first = capsys.readouterr().err.splitlines()[0]
    assert first == (
        f"reading {REFERENCE / 'default'}, the only profile folder under {REFERENCE} "
        f"(--profile names another)"
    )
    assert main(["table", "--results", str(REPO / "results"), "--out", str(tmp_path / "all")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "holds several profiles" in err and "reference/default" in err
    assert len(err.splitlines()) == 1


@pytest.mark.parametrize("name", ["../../../evil", "a/b", "..", ".hidden", "Upper", "with space", ""])
def test_method_names_that_are_not_safe_folder_names_are_refused(name):
    with pytest.raises(ValueError, match="use lowercase letters, digits, '-' and '_'") as caught:
        agents.register(name, lambda config, seed, device: None, dict)
    assert "\n" not in str(caught.value) and name not in agents.registry.names()
