"""The runner end to end on a tiny real grid: a rerun does no work, damaged cells are recomputed to
the same bytes, shared recipes train once, and every bad input is one line, a non-zero exit and no
files."""

from __future__ import annotations

import json
import shutil

import pytest
from benchmark_helpers import TINY, cli_args, run_cli, snapshot

from benchmark import store
from benchmark.cli import main

GRID = [
    "--methods",
    "mrpl",
    "mrpl-nodemo",
    "he-ng",
    "--suites",
    "sim",
    "pegs14",
    "--seeds",
    "0",
    "--backend",
    "serial",
]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished tiny run: its root, and the bytes of its result files."""
    root = tmp_path_factory.mktemp("results")
    out = run_cli(cli_args(root, *GRID))
    assert out.returncode == 0, out.stderr
    return root, snapshot(root / "smoke")


def test_grid_layout_and_shared_recipe(finished):
    root, files = finished
    cells = sorted({name.rsplit("/", 1)[0] for name in files})
    assert cells == [
        "pegs14/he-ng/seed=0",
        "pegs14/mrpl-nodemo/seed=0",
        "pegs14/mrpl/seed=0",
        "sim/he-ng/seed=0",
        "sim/mrpl-nodemo/seed=0",
        "sim/mrpl/seed=0",
    ]
    # only the recipe owner trains; it evaluates every method of the recipe
    assert [n for n in files if n.endswith("train.csv")] == ["sim/mrpl/seed=0/train.csv"]
    train = files["sim/mrpl/seed=0/train.csv"].decode().splitlines()
    assert train[0] == "iteration,env_steps,method,task,metric,value"
    evaluated = {line.split(",")[2] for line in train[1:] if ",eval_return," in line}
    assert evaluated == {"mrpl", "mrpl-nodemo", "mrpl-demo-aim"}
    assert {line.split(",")[0] for line in train[1:] if ",eval_return," in line} == {"0", "1", "2"}
    # and logs what its encoder knows at each evaluation (one summary row per measure, no task)
    encoder = [line.split(",") for line in train[1:] if ",encoder_r2," in line]
    assert [(r[0], r[2], r[3]) for r in encoder] == [("0", "mrpl", ""), ("1", "mrpl", ""), ("2", "mrpl", "")]
    assert sorted(p.name for p in (root / "smoke/sim/mrpl/seed=0/checkpoints").iterdir()) == [
        "iter_000001.pt",
        "iter_000002.pt",
    ]
    assert not (root / "smoke/sim/mrpl-nodemo/seed=0/checkpoints").exists()
    adapt = files["pegs14/mrpl/seed=0/adapt.csv"].decode().splitlines()
    assert adapt[0] == "task,label,session,trial,env_steps,metric,value"
    rows = [line.split(",") for line in adapt[1:]]
    assert {(r[0], r[2], r[3]) for r in rows} == {(t, s, k) for t in "01" for s in "01" for k in "01"}
    assert {r[5] for r in rows} == {"return", "success", "insertion_step", "peak_force"}
    config = json.loads(files["pegs14/mrpl/seed=0/config.json"])
    assert config["recipe"] == "mrpl" and config["run"]["iterations"] == 2 and config["run"]["sessions"] == 2
    manifest = json.loads((root / "smoke/sim/mrpl/seed=0/manifest.json").read_text())
    assert manifest["torch_threads"] == 1 and manifest["packages"]["torch"] and "wall_s" in manifest


def test_second_run_does_no_work(finished):
    root, files = finished
    marker = root / "smoke/sim/mrpl/seed=0/DONE"
    before = marker.stat().st_mtime_ns
    out = run_cli(cli_args(root, *GRID))
    assert out.returncode == 0, out.stderr
    assert "6 of 6 cells already complete" in out.stderr
    assert marker.stat().st_mtime_ns == before
    assert snapshot(root / "smoke") == files


def test_corrupt_and_partial_cells_are_recomputed_to_the_same_bytes(finished):
    root, files = finished
    profile = root / "smoke"
    train = profile / "sim/mrpl/seed=0/train.csv"
    train.write_bytes(train.read_bytes()[:-25])  # a truncated metrics file
    (profile / "pegs14/he-ng/seed=0/DONE").unlink()  # a missing marker
    (profile / "sim/mrpl-nodemo/seed=0/adapt.csv").write_text("task,label\n1,2\n")  # garbage
    assert store.inspect_cell(profile / "sim/mrpl/seed=0").state == "corrupt"
    out = run_cli(cli_args(root, *GRID))
    assert out.returncode == 0, out.stderr
    assert "sim/mrpl/seed=0: train.csv is truncated" in out.stderr
    assert "recomputing" in out.stderr
    assert "3 of 6 cells already complete" in out.stderr
    assert snapshot(profile) == files


def test_damaged_trained_model_is_retrained_from_the_checkpoint_before(finished):
    root, files = finished
    final = root / "smoke/sim/mrpl/seed=0/checkpoints/iter_000002.pt"
    final.write_bytes(final.read_bytes()[:-100])
    out = run_cli(cli_args(root, *GRID))
    assert out.returncode == 0, out.stderr
    assert "checkpoints/iter_000002.pt differs from what was written" in out.stderr
    assert "iter_000002.pt is unreadable" in out.stderr
    # the marker holds the checkpoint's hash: the retrained model is byte-identical to the first
    assert snapshot(root / "smoke") == files


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--methods", "mrpl", "nosuch"], "unknown method 'nosuch'"),
        (["--suites", "sim", "moon"], "unknown suite 'moon'"),
        (["--seeds", "0", "x1"], "seeds must be integers, got 'x1'"),
        (["--seeds", "1.5"], "seeds must be integers, got '1.5'"),
        (["--set", "run.iterations=0"], "run.iterations must be a positive integer"),
        (["--set", "run.adapt_trials=-1"], "run.adapt_trials must be a positive integer"),
        (["--set", "run.itrations=3"], "unknown field run.itrations"),
        (["--set", "methods.mrpl.batch_sise=3"], "unknown field methods.mrpl.batch_sise"),
        (["--set", "methods.mrpl.batch_size=0"], "batch_size must be positive"),
        (["--set", "methods.mrpl.batch_size=big"], "methods.mrpl.batch_size must be an integer"),
        (["--set", "methods.nosuch.x=1"], "unknown method 'nosuch'"),
        (["--set", "run.iterations"], "malformed override"),
        (["--profile", "huge"], "unknown profile 'huge'"),
        (["--backend", "cloud"], "unknown backend 'cloud'"),
        (["--workers", "0"], "--workers must be a positive integer"),
        (["--workers", "2"], "--workers does not apply to --backend serial"),
        (["--set", "methods.mrpl.lr=nan"], "methods.mrpl.lr must be a finite number, got nan"),
        (["--set", "methods.mrpl.lr=inf"], "methods.mrpl.lr must be a finite number, got inf"),
        (["--set", "methods.maml.fast_lr=-inf"], "methods.maml.fast_lr must be a finite number"),
        (["--set", "run.train_tasks=41"], "run.train_tasks=41, but suite sim has 40 training tasks"),
        (["--set", "run.eval_tasks=50"], "run.eval_tasks=50, but suite sim has 20 test tasks"),
        (["--set", "run.test_tasks=99"], "run.test_tasks=99, but no suite has that many test tasks (sim: 20"),
        (["--address", "127.0.0.1:6379"], "--address is only for --backend ray"),
        (["--connect-timeout", "0"], "--connect-timeout must be a positive number"),
    ],
)
def test_bad_input_is_one_line_nonzero_and_writes_nothing(tmp_path, capsys, extra, words):
    root = tmp_path / "res"
    code = main(["run", "--results", str(root), "--profile", "smoke", "--backend", "serial", *extra])
    err = capsys.readouterr().err
    assert code != 0
    assert words in err, err
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert not root.exists()


@pytest.mark.parametrize("results", ["/proc/mrpl-bench-test", "/dev/null/results"])
def test_impossible_results_folder_is_one_line_before_any_work(capsys, results):
    code = main(
        [
            "run",
            "--results",
            results,
            "--profile",
            "smoke",
            "--backend",
            "serial",
            "--methods",
            "he-ng",
            "--set",
            "run.skip=[]",
        ]
    )
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1
    assert err.startswith(f"error: cannot write results to {results}/smoke: "), err


def test_unreachable_ray_cluster_is_an_error_within_the_timeout(tmp_path):
    # refused at once; and a port that answers but is no Ray head: abandoned after --connect-timeout
    import socket
    import time

    grid = ["--methods", "he-ng", "--suites", "sim", "--backend", "ray", "--connect-timeout", "4"]
    out = run_cli(cli_args(tmp_path / "res", *grid, "--address", "127.0.0.1:1"), timeout=120)
    assert out.returncode == 2, out.stderr
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("error: cannot reach the Ray cluster at 127.0.0.1:1"), out.stderr
    token = tmp_path / "auth_token"  # with a token, Ray retries the silent port for ever
    token.write_text("0123456789abcdef" * 4)
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        address = f"127.0.0.1:{listener.getsockname()[1]}"
        started = time.monotonic()
        out = run_cli(
            cli_args(tmp_path / "res", *grid, "--address", address),
            timeout=120,
            env={"RAY_AUTH_TOKEN_PATH": str(token)},
        )
        took = time.monotonic() - started
    assert out.returncode == 2, out.stderr
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: could not join the Ray cluster at {address} within 4 s"), out.stderr
    assert took < 60
    assert not (tmp_path / "res").exists()


def test_results_path_that_is_a_file(tmp_path, capsys):
    path = tmp_path / "results.txt"
    path.write_text("keep me")
    assert main(["run", "--results", str(path), "--profile", "smoke", "--methods", "he-ng"]) != 0
    err = capsys.readouterr().err
    assert "is a file, not a folder" in err and err.count("\n") == 1
    assert path.read_text() == "keep me"


def test_cell_with_another_config_is_an_error_and_is_kept(finished, capsys):
    root, files = finished
    code = main(cli_args(root, *GRID, sets=[*TINY, "run.iterations=3"]))
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1
    assert "sim/mrpl/seed=0" in err and "iterations: 2 on disk, 3 requested" in err
    assert snapshot(root / "smoke") == files


def test_status_reports_done_and_remaining(finished, capsys):
    root, _ = finished
    args = [
        "status",
        *cli_args(root, "--methods", "mrpl", "he-ng", "he-dg", "--suites", "sim", "pegs14", "--seeds", "0")[
            1:
        ],
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "done      sim/mrpl/seed=0  took 0:" in out and "remaining sim/he-dg/seed=0" in out
    assert "4 done, 0 running, 0 failed, 2 remaining of 6 cells" in out
    # the finished cells' summed time, from their manifests (what the grid cost, whatever ran in parallel)
    from benchmark.runner.display import format_duration

    done = [
        root / "smoke" / suite / method / "seed=0"
        for suite in ("sim", "pegs14")
        for method in ("mrpl", "he-ng")
    ]
    walls = [json.loads((cell / "manifest.json").read_text())["wall_s"] for cell in done]
    summed = out.splitlines()[-2]  # "(n resumed: ...)" follows when an earlier test resumed a cell
    assert summed.startswith(f"summed cell time {format_duration(sum(walls))} over 4 finished cells"), summed


def test_run_help_lists_every_run_field(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    assert "run.checkpoint_every: Save a resumable checkpoint" in out


def test_render_snapshot_of_a_trained_policy_after_one_trial(finished, tmp_path):
    root, _ = finished
    out = tmp_path / "mrpl.png"
    assert (
        main(
            [
                "render",
                "--profile",
                "smoke",
                "--results",
                str(root),
                "--method",
                "mrpl",
                "--seed",
                "0",
                "--trial",
                "1",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("method, trial", [("mrpl", 1), ("he-ng", 0)])
def test_the_rendered_episode_is_the_trial_the_cell_logged(finished, tmp_path, method, trial):
    """Render replays session 0's trial of the cell: the same states and actions, step for step,
    as that session's trial rolled out through its sampler (as the cell ran it), and the return,
    success and insertion step the cell wrote to adapt.csv, to the bit."""
    import numpy as np
    import pandas as pd

    from benchmark.runner.render_trial import EpisodeRecord, _trained_state, render_policy
    from benchmark.runner.seeds import CellSeeds
    from benchmark.runner.sessions import adaptation_agent, adaptation_session
    from tasks import suites

    root, _ = finished
    record = EpisodeRecord()
    render_policy(root, "smoke", "sim", method, 0, None, trial, tmp_path / "x.png", record=record)

    state, config = _trained_state(root / "smoke", "sim", method, 0)
    suite = suites.load("sim", "test", config["run"]["task_seed"])
    task_id = suite.task_ids[0]
    own = CellSeeds.of(0, "sim", method, config.get("recipe"))
    agent = adaptation_agent(method, own, 0, "cpu", config["method_config"], state, suite)
    session = adaptation_session(agent, suite, task_id, own, 0, suite.demonstration(task_id), 1)
    logged = session.run(trial + 1)[-1][0]
    assert np.array_equal(np.array(record.states[:-1]), logged.obs)
    assert np.array_equal(np.array(record.states[1:]), logged.next_obs)
    assert np.array_equal(np.array(record.actions), logged.actions)
    assert np.array_equal(np.array(record.rewards), logged.rewards)

    rows = pd.read_csv(store.cell_dir(root / "smoke", store.CellId("sim", method, 0)) / "adapt.csv")
    mine = rows[(rows.task == task_id) & (rows.session == 0) & (rows.trial == trial)].set_index("metric")
    assert float(mine.loc["return", "value"]) == float(np.sum(np.array(record.rewards)))
    assert float(mine.loc["success", "value"]) == float(logged.succeeded)
    assert len(record.actions) == len(logged)


def test_render_of_an_unfinished_cell_is_an_error(finished, capsys, tmp_path):
    root, _ = finished
    assert (
        main(
            [
                "render",
                "--profile",
                "smoke",
                "--results",
                str(root),
                "--method",
                "pearl",
                "--out",
                str(tmp_path / "x.png"),
            ]
        )
        != 0
    )
    assert "no finished cell" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_render_start_end_and_strip_of_frames(finished, tmp_path, capsys):
    import imageio.v2 as imageio

    root, _ = finished
    common = ["render", "--profile", "smoke", "--results", str(root), "--method", "he-ng", "--seed", "0"]
    images = {}
    for frames in ("start", "end", "strip"):
        out = tmp_path / f"{frames}.png"
        assert main([*common, "--frames", frames, "--strip-count", "4", "--out", str(out)]) == 0
        images[frames] = imageio.imread(out)
    height, width = images["start"].shape[:2]
    assert images["end"].shape[:2] == (height, width)
    assert not (images["start"] == images["end"]).all()  # the peg moved during the episode
    assert images["strip"].shape[:2] == (height, 4 * width + 3 * 4)
    assert (images["strip"][:, :width] == images["start"]).all()
    assert (images["strip"][:, -width:] == images["end"]).all()
    assert main([*common, "--out", str(tmp_path / "default.png")]) == 0  # the end, as before
    assert (imageio.imread(tmp_path / "default.png") == images["end"]).all()
    capsys.readouterr()


def test_render_beside_draws_two_methods_from_one_reset(finished, tmp_path, capsys):
    """``--beside``: the first method's strip above the second's, both from the first one's reset:
    the strips' first frames (the reset) are the same picture, their episodes are not."""
    import imageio.v2 as imageio

    root, _ = finished
    common = ["render", "--profile", "smoke", "--results", str(root), "--seed", "0", "--strip-count", "3"]
    alone = tmp_path / "alone.png"
    assert main([*common, "--method", "mrpl", "--frames", "strip", "--out", str(alone)]) == 0
    out = tmp_path / "beside.png"
    pair = ["--method", "mrpl", "--beside", "he-ng"]
    assert main([*common, *pair, "--out", str(out)]) == 0
    top, both = imageio.imread(alone), imageio.imread(out)
    height, width = top.shape[:2]
    assert both.shape[:2] == (2 * height + 4, width)
    assert (both[:height] == top).all()  # the first method's trial, as render draws it alone
    frame = (width - 2 * 4) // 3
    assert (both[height + 4 :, :frame] == top[:, :frame]).all()  # the same reset
    assert not (both[height + 4 :] == top).all()  # another policy's episode
    assert main([*common, *pair, "--out", str(tmp_path / "x.mp4")]) == 2
    assert "writes a .png" in capsys.readouterr().err


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--frames", "middle", "--out", "x.png"], "--frames must be one of start, end, strip"),
        (["--frames", "strip", "--out", "x.mp4"], "--frames is for a .png picture"),
        (["--frames", "strip", "--strip-count", "1", "--out", "x.png"], "--strip-count must be at least 2"),
        (["--out", "/proc/mrpl-bench-test.png"], "cannot write the picture to /proc"),
        (["--out", "/dev/null/x.png"], "cannot write the picture to /dev/null"),
    ],
)
def test_render_bad_requests_are_one_line_before_any_work(finished, capsys, extra, words):
    root, _ = finished
    code = main(["render", "--profile", "smoke", "--results", str(root), "--method", "he-ng", *extra])
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and words in err, err


def test_fields_lists_a_methods_settings_with_help(capsys):
    assert main(["fields", "mrpl", "--profile", "smoke"]) == 0
    out = capsys.readouterr().out
    assert "methods.mrpl.batch_size = 32  # default 256" in out and "Transitions per task" in out
    assert main(["fields", "nosuch"]) != 0


def test_fields_shows_the_profiles_values_with_overrides(capsys):
    assert main(["fields", "--profile", "smoke", "--set", "run.eval_every=3"]) == 0
    out = capsys.readouterr().out
    assert "\nrun.iterations = 2  # default 20\n" in out
    assert "\nrun.eval_every = 3  # default 5\n" in out
    assert "\nrun.torch_threads = 1\n" in out  # the same as the built-in default: no mark
    # a method sharing a recipe shows what it inherits from the recipe owner's table
    assert main(["fields", "mrpl-nodemo", "--profile", "smoke"]) == 0
    assert "methods.mrpl-nodemo.batch_size = 32  # default 256" in capsys.readouterr().out


def test_fields_of_a_users_method_with_import(tmp_path, monkeypatch, capsys):
    (tmp_path / "my_fields_method.py").write_text(
        "from agents import registry\n"
        "registry.register('my-he-fields', 'agents.baselines:HENGAgent',\n"
        "                  'agents.baselines:HandEngineeredConfig', recipe='he-ng', trains=False)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    assert main(["fields", "my-he-fields", "--import", "my_fields_method"]) == 0
    out = capsys.readouterr().out
    assert "methods.my-he-fields." in out or "my-he-fields has no settings" in out


def test_figures_and_table_outputs_that_cannot_be_written(finished, tmp_path, capsys):
    root, _ = finished
    a_file = tmp_path / "a_file"
    a_file.write_text("keep me")
    for command, out, words in (
        ("figures", "/dev/null/x", "cannot write figures to /dev/null/x"),
        ("table", str(a_file), "it is a file, not a folder"),
    ):
        assert main([command, "--results", str(root), "--out", out]) != 0
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, err
    assert a_file.read_text() == "keep me"


def test_table_writes_beside_the_results_and_picks_the_profile_last_run(finished, tmp_path, capsys):
    root, _ = finished
    results = tmp_path / "results"
    shutil.copytree(root / "smoke", results / "smoke")
    assert main(["table", "--results", str(results)]) == 0  # the only profile; output beside it
    assert (results / "smoke/figures/table1.md").is_file()
    shutil.copytree(root / "smoke", results / "other")
    assert main(["table", "--results", str(results)]) != 0
    assert "holds several profiles (other, smoke); name one" in capsys.readouterr().err
    store.record_last_run(results, "other", "smoke")
    assert main(["table", "--results", str(results)]) == 0
    assert f"reading {results / 'other'}, the profile last run into {results}" in capsys.readouterr().err
    assert (results / "other/figures/table1.md").is_file()


def test_table_from_the_run(finished, tmp_path):
    root, _ = finished
    out = tmp_path / "tables"
    assert main(["table", "--results", str(root), "--profile", "smoke", "--out", str(out)]) == 0
    assert "mrpl" in (out / "table1_extended.csv").read_text().lower()


def test_a_users_method_registered_in_their_own_module_runs_in_pool_workers(tmp_path):
    (tmp_path / "my_methods.py").write_text(
        "from agents import registry\n"
        "registry.register('my-he', 'agents.baselines:HENGAgent', 'agents.baselines:HandEngineeredConfig',\n"
        "                  recipe='he-ng', trains=False)\n"
    )
    env_root = tmp_path / "res"
    out = run_cli(
        cli_args(
            env_root,
            "--import",
            "my_methods",
            "--methods",
            "my-he",
            "--suites",
            "sim",
            "--seeds",
            "0",
            "--backend",
            "local",
            "--workers",
            "1",
        ),
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert (env_root / "smoke/sim/my-he/seed=0/DONE").exists()
    out = run_cli(cli_args(env_root, "--import", "no_such_module", "--methods", "he-ng"), cwd=tmp_path)
    assert out.returncode == 2 and "cannot import module 'no_such_module'" in out.stderr
    # drawn without the module that registers it, the method would be drawn as another: refused once
    out = run_cli(["table", "--results", str(env_root)], cwd=tmp_path)
    assert out.returncode == 2 and out.stderr == (
        f"error: the results in {env_root / 'smoke'} hold method(s) my-he that no module registers "
        f"here: pass --import with the module(s) that register them, as the run did\n"
    )
    out = run_cli(["table", "--results", str(env_root), "--import", "my_methods"], cwd=tmp_path)
    assert out.returncode == 0 and "Warning" not in out.stderr, out.stderr


def test_reproduce_runs_then_draws(tmp_path):
    out = run_cli(
        [
            "reproduce",
            "--profile",
            "smoke",
            "--methods",
            "he-ng",
            "he-dg",
            "--seeds",
            "0",
            "--suites",
            "sim",
            "pegs14",
            "--set",
            "run.skip=[]",
            "--backend",
            "serial",
            "--results",
            str(tmp_path / "res"),
        ]
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "res/smoke/pegs14/he-dg/seed=0/DONE").exists()
    # by default beside the results it drew from; committed figures only when --out names them
    figures = tmp_path / "res/smoke/figures"
    assert (figures / "claims.md").exists() and (figures / "table1.md").exists()
    assert f" files to {figures}\n" in out.stderr
