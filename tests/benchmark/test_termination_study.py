"""The termination study: the ``termination`` profile's grid and MRPL's authors'-SAC twin.

The study trains MRPL at the default profile's tuned SAC values and at the authors' on ``sim`` and on
``sim-fixedhorizon`` (``sim`` under the authors' episode end), with HE-DG and HE-Spiral on the same
resets, three seeds each. What is checked here: the profile lists exactly that grid at the default
profile's budgets; the twin differs from MRPL in the three SAC values only, which are the authors'
(and a profile that sets one of them otherwise is refused in one line); the twin is a registered
method of its own recipe, not privileged, built on MRPL's class.
"""

from __future__ import annotations

import dataclasses

import pytest

from agents import registry
from agents.mrpl import MRPLAgent
from agents.mrpl_config import AUTHORS_SAC, AuthorsSACConfig, MRPLConfig
from agents.variants import MRPLVariant
from benchmark.config import ConfigError, load_profile, method_config, method_settings
from benchmark.runner.grid import plan
from tasks import suites
from tasks.episode import FIXED_HORIZON, TERMINAL

TWIN = "mrpl-authorsac"
STUDY_SUITES = ("sim", "sim-fixedhorizon")
AUTHORS = {"target_entropy": None, "reward_scale": 100.0, "gamma": 0.99}
"""The authors' SAC values (code4MRPL's configs, as the long-authors profile states them)."""
TUNED = {"target_entropy": -3.0, "reward_scale": 300.0, "gamma": 0.9}
"""The default profile's tuned SAC values."""


def test_the_profile_lists_the_study_at_the_default_budgets():
    study, default = load_profile("termination"), load_profile("default")
    assert study.run.suites == STUDY_SUITES and study.run.seeds == (0, 1, 2) and study.run.skip == ()
    assert study.run.methods == ("mrpl", TWIN, "he-dg", "he-spiral")
    same = {f.name for f in dataclasses.fields(study.run)} - {"suites", "methods", "seeds", "skip"}
    assert {f: getattr(study.run, f) for f in same} == {f: getattr(default.run, f) for f in same}
    assert [suites.info(s).episode_end for s in STUDY_SUITES] == [TERMINAL, FIXED_HORIZON]
    assert method_config(study, "mrpl") == method_config(default, "mrpl")  # MRPL as the default runs it


@pytest.mark.parametrize("profile", ["termination", "default"])
def test_the_twin_differs_from_mrpl_in_the_three_sac_values_only(profile):
    resolved = load_profile(profile)
    tuned, twin = method_config(resolved, "mrpl"), method_config(resolved, TWIN)
    assert {k for k in tuned if tuned[k] != twin[k]} == set(AUTHORS) == set(AUTHORS_SAC)
    assert {k: twin[k] for k in AUTHORS} == AUTHORS
    assert {k: tuned[k] for k in TUNED} == TUNED
    assert {k: MRPLConfig.__dataclass_fields__[k].default for k in AUTHORS} == AUTHORS
    assert type(method_settings(resolved, TWIN)) is AuthorsSACConfig


def test_a_tuned_value_for_the_twin_is_refused_in_one_line():
    for override, value in (("reward_scale", "300.0"), ("target_entropy", "-3.0"), ("gamma", "0.9")):
        resolved = load_profile("termination", [f"methods.{TWIN}.{override}={value}"])
        with pytest.raises(ConfigError, match=f"{override} is held at the authors'") as caught:
            method_settings(resolved, TWIN)
        assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="reward_scale is held"):
        AuthorsSACConfig(reward_scale=300.0)


def test_the_twin_is_mrpl_with_its_own_recipe_not_privileged():
    info = registry.info(TWIN)
    assert info.recipe == TWIN and info.trains and info.uses_demonstration and not info.privileged
    assert (info.role, info.ablation_of, info.variant) == ("ablation", "mrpl", MRPLVariant(residual=True))
    agent = registry.make(TWIN, seed=0, policy_hidden=[8], critic_hidden=[8], encoder_hidden=[8])
    assert type(agent) is MRPLAgent and isinstance(agent.config, AuthorsSACConfig)
    assert agent.scales.reward_scale == 100.0 and agent.learner.gamma == 0.99
    assert agent.learner.target_entropy is None and not agent.learner.log_alpha.requires_grad  # alpha = 1


def test_the_plan_trains_both_recipes_on_both_suites_and_runs_the_baselines_there(tmp_path):
    cells = {str(s.cell): s for s in plan(load_profile("termination"), tmp_path)}
    methods = ("mrpl", TWIN, "he-dg", "he-spiral")
    grid = {f"{s}/{m}/seed={n}" for s in STUDY_SUITES for m in methods for n in (0, 1, 2)}
    assert set(cells) == grid
    trained = {c for c, spec in cells.items() if spec.trains}
    assert trained == {c for c in grid if c.split("/")[1] in ("mrpl", TWIN)}
    for name in trained:
        recipe = name.split("/")[1]  # each owner evaluates its recipe's methods: the twin only itself
        assert set(cells[name].evaluated) == {m for m in registry.names() if registry.recipe_of(m) == recipe}
        assert cells[name].config["episode_end"] == suites.info(name.split("/")[0]).episode_end
    assert set(cells[f"sim/{TWIN}/seed=0"].evaluated) == {TWIN}
    assert not any(tmp_path.iterdir())  # planning writes nothing
