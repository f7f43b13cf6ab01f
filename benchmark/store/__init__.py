"""The results store, and the owner of the results contract: one folder per cell, written
atomically and closed by a completion marker.

Layout (``layout``; docs/ARCHITECTURE.md, "Results store", the contract with the analysis)::

    <root>/<profile>/<suite>/<method>/seed=<n>/
        config.json  manifest.json  train.csv (recipe owners)  adapt.csv  checkpoints/  DONE

One module a job: ``layout`` (cell ids, folder and file names, CSV columns), ``files`` (atomic
writes, exact JSON and CSV bytes, hashes), ``validate`` (the one CSV validator), ``cells`` (a
cell's state, its completion marker, the damage checks), ``checkpoints`` (save, load, the trained
model), ``progress_files`` (progress files), ``runs`` (the run lock, ``.last-run``) and ``profiles`` (the
one resolver from a results path to a profile folder). The runner, the analysis, the CLI and the
tools read and write through them; ``from benchmark import store`` gives the names below.
"""

from __future__ import annotations

from benchmark.store.cells import (
    CellState,
    check_config,
    clear_results,
    episode_end_reading,
    finished_cell_folders,
    finished_under_other_config,
    holds_cells,
    inspect_cell,
    inspect_logs,
    link_problem,
    mark_done,
    placement_problem,
    read_config,
    remove_cell,
    reward_reading,
    stale_episode_end,
    stale_reading,
    unshipped_checkpoints,
    verify_logs,
)
from benchmark.store.checkpoints import (
    CHECKPOINT_KEYS,
    KEEP_CHECKPOINTS,
    from_safe,
    load_checkpoint,
    load_latest_checkpoint,
    load_trained_state,
    save_checkpoint,
    to_safe,
)
from benchmark.store.files import (
    canonical_json,
    check_writable,
    csv_bytes,
    format_field,
    sha256,
    write_atomic,
)
from benchmark.store.layout import (
    ADAPT_COLUMNS,
    ADAPT_CSV,
    ADAPT_METRICS,
    CHECKPOINTS,
    CONFIG,
    CSV_COLUMNS,
    DONE,
    LAST_RUN,
    MANIFEST,
    MAY_BE_EMPTY,
    PROGRESS,
    RESULT_FILES,
    RUN_LOCK,
    SEED_PREFIX,
    TEXT_COLUMNS,
    TRAIN_COLUMNS,
    TRAIN_CSV,
    CellId,
    StoreError,
    cell_dir,
    cell_folders,
    checkpoint_iterations,
    checkpoint_path,
    is_profile_dir,
    latest_checkpoint_iteration,
    place_of,
    progress_path,
    seed_of_folder,
)
from benchmark.store.profiles import find_profile_dir, profile_or_last_run, profile_to_read
from benchmark.store.progress_files import clear_progress, read_progress, write_progress
from benchmark.store.runs import last_run, record_last_run, run_lock
from benchmark.store.validate import CsvProblem, check_csv, read_rows

__all__ = [
    "ADAPT_COLUMNS",
    "ADAPT_CSV",
    "ADAPT_METRICS",
    "CHECKPOINTS",
    "CHECKPOINT_KEYS",
    "CONFIG",
    "CSV_COLUMNS",
    "DONE",
    "KEEP_CHECKPOINTS",
    "LAST_RUN",
    "MANIFEST",
    "MAY_BE_EMPTY",
    "PROGRESS",
    "RESULT_FILES",
    "RUN_LOCK",
    "SEED_PREFIX",
    "TEXT_COLUMNS",
    "TRAIN_COLUMNS",
    "TRAIN_CSV",
    "CellId",
    "CellState",
    "CsvProblem",
    "StoreError",
    "canonical_json",
    "cell_dir",
    "cell_folders",
    "check_config",
    "check_csv",
    "check_writable",
    "checkpoint_iterations",
    "checkpoint_path",
    "clear_progress",
    "clear_results",
    "csv_bytes",
    "episode_end_reading",
    "find_profile_dir",
    "finished_cell_folders",
    "finished_under_other_config",
    "reward_reading",
    "stale_episode_end",
    "stale_reading",
    "format_field",
    "from_safe",
    "holds_cells",
    "inspect_cell",
    "inspect_logs",
    "is_profile_dir",
    "last_run",
    "latest_checkpoint_iteration",
    "link_problem",
    "load_checkpoint",
    "load_latest_checkpoint",
    "load_trained_state",
    "mark_done",
    "place_of",
    "placement_problem",
    "profile_or_last_run",
    "profile_to_read",
    "progress_path",
    "read_config",
    "read_progress",
    "read_rows",
    "record_last_run",
    "remove_cell",
    "run_lock",
    "save_checkpoint",
    "seed_of_folder",
    "sha256",
    "to_safe",
    "unshipped_checkpoints",
    "verify_logs",
    "write_atomic",
    "write_progress",
]
