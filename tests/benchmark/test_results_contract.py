"""The results contract has one owner, the store: the analysis, the CLI and the tools resolve a
results path, name a cell's files and validate its CSVs through ``benchmark.store`` and nothing of
their own, so that a folder one of them accepts the others accept, and one they refuse is refused
by each with the same one line."""

from __future__ import annotations

import shutil

import pytest

from benchmark import store
from benchmark.analysis import frames, load_results
from benchmark.cli import main
from benchmark.store import CellId
from tools import latent_readings


def _profile(root, name):
    """A profile folder in the store's layout (a suite folder is what makes one), with no cells."""
    (root / name / "sim").mkdir(parents=True)
    return root / name


def test_the_analysis_the_cli_and_the_tools_resolve_a_results_path_through_one_function(tmp_path, capsys):
    assert frames.find_profile_dir is store.find_profile_dir  # no resolver of their own
    one = _profile(tmp_path / "one", "reference/default")
    notes = []
    chosen = store.profile_to_read(tmp_path / "one", None, notes.append)  # what figures and table read
    assert chosen == load_results(tmp_path / "one").root == store.find_profile_dir(tmp_path / "one") == one
    assert notes == [
        f"reading {one}, the only profile folder under {tmp_path / 'one'} (--profile names another)"
    ]

    _profile(tmp_path / "two", "mine/smoke")
    _profile(tmp_path / "two", "theirs/smoke")
    with pytest.raises(ValueError) as caught:
        load_results(tmp_path / "two", "smoke")
    expected = f"error: {caught.value}\n"
    assert "ambiguous" in expected and expected.count("\n") == 1
    assert main(["figures", "--results", str(tmp_path / "two"), "--profile", "smoke"]) == 2
    assert capsys.readouterr().err == expected
    assert main(["table", "--results", str(tmp_path / "two"), "--profile", "smoke"]) == 2
    assert capsys.readouterr().err == expected

    with pytest.raises(ValueError) as caught:
        load_results(tmp_path / "two")  # several profiles and none named
    assert latent_readings.main([str(tmp_path / "two")]) == 2
    assert capsys.readouterr().err == f"error: {caught.value}\n"


def test_the_profile_a_command_uses_without_one_named(tmp_path):
    assert store.profile_or_last_run(tmp_path, None, "default") == "default"
    assert store.profile_or_last_run(tmp_path, "paper", "default") == "paper"
    store.record_last_run(tmp_path, "mine", "profiles/mine.toml")
    (tmp_path / "mine").mkdir()
    assert store.profile_or_last_run(tmp_path, None, "default") == "profiles/mine.toml"  # run, status
    assert store.profile_or_last_run(tmp_path, None, "default", "profile") == "mine"  # render


def test_results_folder_layouts(tmp_path):
    """One and two levels down, picked by path or by name; the errors name what was found."""
    smoke = _profile(tmp_path / "a", "smoke")
    assert store.find_profile_dir(tmp_path / "a") == smoke
    assert store.find_profile_dir(smoke) == smoke
    shutil.copytree(smoke, tmp_path / "b" / "reference" / "smoke")
    assert store.find_profile_dir(tmp_path / "b") == tmp_path / "b" / "reference" / "smoke"  # two levels down
    shutil.copytree(smoke, tmp_path / "b" / "smoke")
    with pytest.raises(store.StoreError, match=r"several profiles \(reference/smoke, smoke\)"):
        store.find_profile_dir(tmp_path / "b")
    assert store.find_profile_dir(tmp_path / "b", "reference/smoke") == tmp_path / "b" / "reference" / "smoke"
    # the exact path first
    assert store.find_profile_dir(tmp_path / "b", "smoke/") == tmp_path / "b" / "smoke"
    shutil.move(tmp_path / "b" / "smoke", tmp_path / "b" / "mine" / "smoke")
    with pytest.raises(store.StoreError, match="ambiguous"):
        store.find_profile_dir(tmp_path / "b", "smoke")
    with pytest.raises(store.StoreError, match="no profile folder 'paper'"):
        store.find_profile_dir(tmp_path / "b", "paper")
    with pytest.raises(store.StoreError, match="is the profile folder 'smoke', not 'paper'"):
        store.find_profile_dir(smoke, "paper")
    with pytest.raises(store.StoreError, match="no results"):
        store.find_profile_dir(tmp_path / "b" / "mine" / "smoke" / "sim")
    with pytest.raises(store.StoreError, match="does not exist"):
        store.find_profile_dir(tmp_path / "nowhere")


ROWS = [(3, "S-0.6", 0, 0, 50, "return", -0.1), (3, "S-0.6", 0, 0, 50, "insertion_step", None)]


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda t: t[:-1], "adapt.csv is truncated"),
        (lambda t: t.replace("session", "sesion"), "adapt.csv has a wrong header"),
        (lambda t: t.replace(",return,", ",return,,"), "adapt.csv line 2 has 8 fields, expected 7"),
        (lambda t: t.replace("-0.1", "abc"), "adapt.csv line 2 has a non-numeric 'value': 'abc'"),
        (lambda t: t.replace(",return,-0.1", ",return,"), "adapt.csv line 2 has a missing 'value'"),
        (lambda t: t.replace("S-0.6", "", 1), "adapt.csv line 2 has a missing 'label'"),
    ],
)
def test_the_store_and_the_analysis_refuse_a_damaged_csv_for_the_same_reason(tmp_path, damage, reason):
    path = tmp_path / store.ADAPT_CSV
    good = store.csv_bytes(store.ADAPT_COLUMNS, ROWS).decode()
    path.write_text(good)
    assert store.check_csv(path) is None  # the empty insertion_step of a failed trial is allowed
    assert frames.read_csv_checked(path, store.ADAPT_COLUMNS)["value"].isna().tolist() == [False, True]
    path.write_text(damage(good))
    assert store.check_csv(path).startswith(reason)
    with pytest.raises(ValueError) as caught:
        frames.read_csv_checked(path, store.ADAPT_COLUMNS)
    assert str(caught.value) == f"corrupt results file {path}: {store.check_csv(path)}"


def test_nan_is_a_number_to_the_store_and_missing_to_the_analysis(tmp_path):
    """The store writes a NaN a cell computed as ``nan`` (its cell is complete); the analysis
    refuses it rather than let it into every aggregate."""
    path = tmp_path / store.TRAIN_CSV
    path.write_bytes(store.csv_bytes(store.TRAIN_COLUMNS, [(1, 10, "mrpl", None, "loss", float("nan"))]))
    assert store.check_csv(path) is None
    with pytest.raises(ValueError, match="line 2 has a NaN 'value'"):
        frames.read_csv_checked(path, store.TRAIN_COLUMNS)


def test_cell_folders_and_places(tmp_path):
    for name in ("seed=1", "seed=-2", "seed=x", "notes"):
        (tmp_path / "sim" / "he-ng" / name).mkdir(parents=True)
    (tmp_path / "sim" / "he-ng" / "seed=3").write_text("a file, not a cell")
    found = store.cell_folders(tmp_path)
    assert [cell for cell, _ in found] == [CellId("sim", "he-ng", -2), CellId("sim", "he-ng", 1)]
    assert all(folder == store.cell_dir(tmp_path, cell) for cell, folder in found)
    pegs = CellId("pegs14", "mrpl", 4)
    assert store.place_of(store.cell_dir(tmp_path, pegs)) == pegs
    assert store.place_of(tmp_path / "sim" / "he-ng" / "seed=x") is None
    assert store.seed_of_folder("seed=7") == 7 and store.seed_of_folder("seed7") is None


def test_read_config_names_a_damaged_file(tmp_path):
    with pytest.raises(store.StoreError, match=r"corrupt results file .*config.json: unreadable"):
        store.read_config(tmp_path)
    (tmp_path / store.CONFIG).write_text("[1, 2]")
    with pytest.raises(store.StoreError, match="not a JSON object"):
        store.read_config(tmp_path)
    store.write_atomic(tmp_path / store.CONFIG, store.canonical_json({"suite": "sim"}))
    assert store.read_config(tmp_path) == {"suite": "sim"}
