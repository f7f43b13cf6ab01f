"""Profiles, overrides and field help: every bad setting is one clear error, nothing silently defaulted."""

from __future__ import annotations

import dataclasses

import pytest

from benchmark.config import (
    ConfigError,
    RunConfig,
    apply_override,
    check_task_counts,
    coerce,
    field_help,
    load_profile,
    parse_value,
    profile_names,
)


def test_shipped_profiles_load_and_every_run_field_has_help():
    assert set(profile_names()) >= {"smoke", "default", "paper"}
    for name in ("smoke", "default", "paper"):
        profile = load_profile(name)
        assert profile.name == name
    helps = field_help(RunConfig)
    assert set(helps) == {f.name for f in dataclasses.fields(RunConfig)}
    assert all(text for text in helps.values()), [k for k, v in helps.items() if not v]
    assert "checkpoint" in helps["checkpoint_every"].lower()


def test_paper_profile_has_the_papers_scale():
    run = load_profile("paper").run
    assert (run.test_tasks, run.sessions, len(run.seeds), run.iterations) == (20, 3, 10, 500)


def test_overrides_reach_run_and_method_tables():
    profile = load_profile(
        "smoke", ["run.iterations=7", "methods.mrpl.batch_size=64", "run.device=cpu"], seeds=(4, 5)
    )
    assert profile.run.iterations == 7
    assert profile.run.seeds == (4, 5)
    assert profile.method_overrides["mrpl"]["batch_size"] == 64


@pytest.mark.parametrize(
    "override, words",
    [
        ("run.iterations=0", "run.iterations must be a positive"),
        ("run.adapt_trials=-3", "run.adapt_trials must be a positive"),
        ("run.iteratons=3", "unknown field run.iteratons"),
        ("run.iterations=2.5", "run.iterations must be an integer"),
        ('run.iterations="3"', "run.iterations must be an integer"),
        ('run.seeds=[1, "a"]', "run.seeds[1] must be an integer"),
        ("run.seeds=[-1]", "run.seeds must be non-negative"),
        ("run.device=tpu", "run.device must be cpu or cuda"),
        ("iterations=3", "malformed override key"),
        ("run.iterations", "malformed override"),
        ("run.iterations=[1,", "malformed value"),
        ("nothing.at.all.x=1", "malformed override key"),
    ],
)
def test_bad_settings_are_one_line_errors_naming_them(override, words):
    with pytest.raises(ConfigError) as info:
        load_profile("smoke", [override])
    message = str(info.value)
    assert words in message
    assert "\n" not in message


def test_unknown_profile_and_missing_profile_file():
    with pytest.raises(ConfigError, match="unknown profile 'smok'"):
        load_profile("smok")
    with pytest.raises(ConfigError, match="does not exist"):
        load_profile("/nonexistent/x.toml")


def test_user_profile_file(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('[run]\nsuites = ["sim"]\nseeds = [3]\niterations = 1\n')
    profile = load_profile(str(path))
    assert (profile.name, profile.run.seeds, profile.run.suites) == ("mine", (3,), ("sim",))
    path.write_text("[run]\nfoo = 1\n")
    with pytest.raises(ConfigError, match="unknown field run.foo"):
        load_profile(str(path))
    path.write_text("[rn]\n")
    with pytest.raises(ConfigError, match="unknown table"):
        load_profile(str(path))
    path.write_text("[run\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_profile(str(path))


def test_values_are_checked_not_converted():
    assert parse_value("3") == 3 and parse_value("2.5") == 2.5 and parse_value("true") is True
    assert parse_value("cuda") == "cuda" and parse_value('["a", "b"]') == ["a", "b"]
    assert coerce(3, float, "x") == 3.0
    assert coerce([1, 2], tuple[int, ...], "x") == (1, 2)
    assert coerce(None, int | None, "x") is None
    with pytest.raises(ConfigError, match="x must be true or false"):
        coerce(1, bool, "x")
    with pytest.raises(ConfigError, match="x must be an integer"):
        coerce(True, int, "x")


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf"), 10**400])
def test_non_finite_floats_are_refused(value):
    # a NaN setting would only fail in training, and would never equal itself in config.json
    with pytest.raises(ConfigError, match="x must be a finite number"):
        coerce(value, float, "x")
    with pytest.raises(ConfigError, match=r"x\[1\] must be a finite number"):
        coerce([1.0, value], tuple[float, ...], "x")
    assert parse_value("nan") != parse_value("nan")  # TOML reads it; the checker refuses it


@pytest.mark.parametrize(
    "override, words",
    [
        ("run.train_tasks=41", "run.train_tasks=41, but suite sim has 40 training tasks"),
        ("run.eval_tasks=21", "run.eval_tasks=21, but suite sim has 20 test tasks"),
        ("run.test_tasks=21", "run.test_tasks=21, but no suite has that many test tasks"),
    ],
)
def test_task_counts_beyond_the_suites_are_refused(override, words):
    check_task_counts(load_profile("smoke").run)
    check_task_counts(load_profile("smoke", ["run.train_tasks=40", "run.test_tasks=20"]).run)
    with pytest.raises(ConfigError, match=words):
        check_task_counts(load_profile("smoke", [override]).run)


def test_apply_override_builds_nested_tables():
    tables: dict = {}
    apply_override(tables, "methods.maml.fast_lr=0.05")
    apply_override(tables, "run.seeds=[1,2]")
    assert tables == {"methods": {"maml": {"fast_lr": 0.05}}, "run": {"seeds": [1, 2]}}


def test_a_profile_that_extends_another_takes_its_tables_and_overrides_field_by_field(tmp_path):
    default = load_profile("default")
    authors = load_profile("authors")
    studies = load_profile("studies")
    assert authors.run.suites == ("sim-authors",) and authors.run.seeds == (0, 1, 2)
    assert studies.run.seeds == default.run.seeds and "sim-tasknoise" in studies.run.suites
    assert authors.run.iterations == default.run.iterations and authors.run.skip == ()
    assert authors.method_overrides["mrpl"] == default.method_overrides["mrpl"]
    path = tmp_path / "mine.toml"
    path.write_text('extends = "default"\n[run]\nseeds = [7]\n[methods.mrpl]\ngamma = 0.5\n')
    mine = load_profile(str(path))
    assert mine.run.seeds == (7,) and mine.run.suites == default.run.suites
    assert mine.method_overrides["mrpl"] == {**default.method_overrides["mrpl"], "gamma": 0.5}
    loop = tmp_path / "loop.toml"
    loop.write_text(f'extends = "{loop}"\n[run]\nseeds = [1]\n')
    with pytest.raises(ConfigError, match="extends it back"):
        load_profile(str(loop))
    path.write_text('extends = "nosuch"\n')
    with pytest.raises(ConfigError, match="unknown profile 'nosuch'"):
        load_profile(str(path))


def test_a_shared_table_is_laid_under_every_method_it_lists(tmp_path):
    default = load_profile("default")
    family = ("mrpl", "mrpl-noresi", "mrpl-privileged", "oracle", "mrpl-demogoal")
    assert all(default.method_overrides[m]["num_train_steps_per_itr"] == 250 for m in family)
    assert default.method_overrides["mrpl-demogoal"]["adaptation_noise_scale"] == 2.5  # its own on top
    path = tmp_path / "mine.toml"
    path.write_text(
        "[run]\nseeds = [0]\n"
        '[shared.pair]\nmethods = ["mrpl", "pearl"]\ngamma = 0.5\nbatch_size = 16\n'
        "[methods.mrpl]\nbatch_size = 8\n"
    )
    mine = load_profile(str(path), ["shared.pair.gamma=0.25"])
    assert mine.method_overrides["mrpl"] == {"gamma": 0.25, "batch_size": 8}  # the method's own wins
    assert mine.method_overrides["pearl"] == {"gamma": 0.25, "batch_size": 16}
    path.write_text(
        '[shared.a]\nmethods = ["mrpl"]\ngamma = 0.5\n[shared.b]\nmethods = ["mrpl"]\ngamma = 0.4\n'
    )
    with pytest.raises(ConfigError, match="gamma from shared.a and shared.b"):
        load_profile(str(path))
    path.write_text("[shared.a]\ngamma = 0.5\n")
    with pytest.raises(ConfigError, match="shared.a must be a table whose methods lists"):
        load_profile(str(path))
