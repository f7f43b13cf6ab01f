"""The method registry: names, recipes, config validation, user registration, the docs example."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import textwrap
from pathlib import Path

import pytest

import agents
from agents import registry
from agents.interface import Agent

BUILTINS = [
    "he-dg",
    "he-ng",
    "maml",
    "mrpl",
    "mrpl-nodemo",
    "mrpl-noresi",
    "mrpl-noresi-nodemo",
    "pearl",
    "random-search",
]
RECIPES = {
    "mrpl": "mrpl",
    "mrpl-nodemo": "mrpl",
    "mrpl-noresi": "mrpl-noresi",
    "mrpl-noresi-nodemo": "mrpl-noresi",
    "pearl": "mrpl-noresi",
    "maml": "maml",
    "he-ng": "he-ng",
    "he-dg": "he-dg",
    "random-search": "random-search",
}


def test_builtin_names_and_recipes() -> None:
    assert set(BUILTINS) <= set(agents.names())
    for name, recipe in RECIPES.items():
        assert agents.recipe_of(name) == recipe


@pytest.mark.parametrize("name", [n for n in BUILTINS if n != "maml"])
def test_make_builds_each_method_with_its_recipe(name: str) -> None:
    agent = agents.make(name, seed=0)
    assert isinstance(agent, Agent)
    assert agent.name == name and agent.recipe == RECIPES[name]
    assert agent.trains == (RECIPES[name] in ("mrpl", "mrpl-noresi"))
    assert agent.uses_demonstration == (name in ("mrpl", "mrpl-noresi", "he-dg"))


def test_unknown_names_and_fields_fail_in_one_line() -> None:
    with pytest.raises(KeyError, match="unknown method 'mrlp'") as err:
        agents.make("mrlp")
    assert "\n" not in str(err.value)
    with pytest.raises(KeyError, match="unknown config field.*learning_rate.*'mrpl'"):
        agents.make("mrpl", learning_rate=1e-3)
    with pytest.raises(KeyError, match="unknown method"):
        agents.recipe_of("nope")


@pytest.mark.parametrize(
    ("field", "value", "error", "pattern"),
    [
        ("batch_size", "256", TypeError, "MRPLConfig.batch_size must be an integer"),
        ("batch_size", 2.5, TypeError, "integer"),
        ("batch_size", True, TypeError, "integer"),
        ("amp_bf16", 1, TypeError, "true or false"),
        ("lr", "fast", TypeError, "number"),
        ("policy_hidden", 300, TypeError, "must be a list"),
        ("policy_hidden", (300, "x"), TypeError, "integer"),
        ("batch_size", 0, ValueError, "must be positive"),
        ("gamma", 1.5, ValueError, r"\[0, 1\]"),
        ("policy_hidden", (), ValueError, "non-empty"),
    ],
)
def test_malformed_config_values_are_rejected(field, value, error, pattern) -> None:
    with pytest.raises(error, match=pattern):
        agents.make("mrpl", **{field: value})


def test_config_values_are_converted_to_their_declared_types() -> None:
    cfg = agents.build_config("mrpl", lr=1, policy_hidden=[64, 64])
    assert cfg.lr == 1.0 and isinstance(cfg.lr, float) and cfg.policy_hidden == (64, 64)
    assert dataclasses.is_dataclass(cfg) and cfg.__dataclass_params__.frozen
    with pytest.raises(ValueError, match="seed"):
        agents.make("he-ng", seed=-1)


def _field_docstrings(cls: type) -> dict[str, str]:
    """Field name -> the string literal right after it in the class body (the --help convention)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:], strict=False):
        literal = isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
        if isinstance(node, ast.AnnAssign) and literal:
            docs[node.target.id] = nxt.value.value
    return docs


@pytest.mark.parametrize("name", ["mrpl", "he-ng", "random-search"])
def test_every_config_field_has_a_docstring(name: str) -> None:
    cls = agents.config_class(name)
    docs = _field_docstrings(cls)
    for f in dataclasses.fields(cls):
        assert docs.get(f.name, "").strip(), f"{cls.__name__}.{f.name} has no docstring"
    assert "latent" in docs.get("latent_size", "latent")


def test_a_method_with_a_broken_import_breaks_only_itself() -> None:
    registry.register("broken-test-method", "agents.no_such_module:Agent", "agents.no_such_module:Config")
    try:
        with pytest.raises(ImportError, match="method 'broken-test-method'"):
            agents.make("broken-test-method")
        assert agents.make("he-ng").name == "he-ng"
    finally:
        registry._REGISTRY.pop("broken-test-method")


def test_register_rejects_duplicates_and_non_dataclass_configs() -> None:
    with pytest.raises(ValueError, match="already registered"):
        agents.register("mrpl", lambda c, seed, device: None, dataclasses.make_dataclass("C", []))
    with pytest.raises(TypeError, match="dataclass"):
        agents.register("x-test", lambda c, seed, device: None, dict)


def test_factory_must_return_an_agent() -> None:
    agents.register(
        "bad-factory-test",
        lambda config, seed, device: object(),
        dataclasses.make_dataclass("Empty", [], frozen=True),
    )
    try:
        with pytest.raises(TypeError, match="not an agents.Agent"):
            agents.make("bad-factory-test")
    finally:
        registry._REGISTRY.pop("bad-factory-test")


def _example_code() -> str:
    """The 'register your own method' example of agents/__init__.py (the indented block after '::')."""
    doc = agents.__doc__
    block = doc.split("Registering your own method")[1].split("::", 1)[1]
    lines = []
    for line in block.splitlines()[1:]:
        if line and not line.startswith("    "):
            break
        lines.append(line)
    return textwrap.dedent("\n".join(lines))


def test_the_documented_registration_example_runs_end_to_end() -> None:
    from tasks import suites

    namespace: dict = {}
    try:
        exec(compile(_example_code(), "agents/__init__.py example", "exec"), namespace)
        agent = namespace["agent"]
        assert "nudge" in agents.names() and agent.config.gain == 0.8 and agent.recipe == "nudge"
        suite = suites.load("sim", "test", 0)
        task = suite.task_ids[0]
        adapter = agent.adapter(task, suite.demonstration(task))
        trial = suite.sampler(0, threads=1).rollouts([task], adapter.policy(), 1)[0]
        adapter.observe(trial)
        assert len(trial) >= 1
    finally:
        registry._REGISTRY.pop("nudge", None)


def test_docs_page_has_the_same_example() -> None:
    page = Path(__file__).resolve().parents[2] / "docs" / "adding_a_method.md"
    text = page.read_text()
    assert 'agents.register("nudge", NudgeAgent, NudgeConfig)' in text
    assert re.search(r"recipe", text)
