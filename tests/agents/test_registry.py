"""The method registry: names, recipes, config validation, user registration, the docs example, and
each built-in method declared in exactly one place (its row of ``agents.catalogue``), with how
figures show it in the presentation layer (``benchmark.analysis.methods``)."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import textwrap
from pathlib import Path

import pytest

import agents
from agents import catalogue, registry
from agents.interface import Agent
from agents.variants import MRPLVariant, PrivilegedVariant
from benchmark.analysis import methods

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
    assert _example_code().strip().replace('\\"', '"') in text
    assert re.search(r"recipe", text)


def _unregister(*names: str) -> None:
    for name in names:
        registry._REGISTRY.pop(name, None)
        registry._PRESENTATION.pop(name, None)


def test_a_registration_declares_the_flags_and_figures_read_how_to_show_it() -> None:
    name = "flags-test-method"
    agents.register(name, "agents.baselines:HENGAgent", "agents.baselines:HandEngineeredConfig")
    agents.register(
        "flags-test-privileged",
        "agents.baselines:HENGAgent",
        "agents.baselines:HandEngineeredConfig",
        recipe="he-ng",
        trains=False,
        uses_demonstration=True,
        privileged=True,
        display_name="Shown",
        color="#123456",
        marker="x",
        order=5,
    )
    agents.register(
        "flags-test-ordered", "agents.baselines:HENGAgent", "agents.baselines:HandEngineeredConfig", order=1
    )
    try:
        plain, marked = registry.info(name), registry.info("flags-test-privileged")
        assert (plain.recipe, plain.trains, plain.uses_demonstration, plain.privileged) == (
            name,
            True,
            False,
            False,
        )
        assert not plain.builtin and plain.variant is None
        assert (marked.recipe, marked.privileged, marked.builtin) == ("he-ng", True, False)
        assert not {"display_name", "color", "marker", "line_style", "order"} & {
            f.name for f in dataclasses.fields(registry.MethodInfo)
        }
        # what a registration passes of how figures show it is stored for the presentation layer
        assert registry.presentation(name) == {}
        assert registry.presentation("flags-test-privileged") == {
            "display_name": "Shown",
            "color": "#123456",
            "marker": "x",
            "order": 5,
        }
        assert methods.display_name(name) == name and methods.line_style(name) == "-"
        assert methods.marker(name) == "o" and methods.color(name) == methods.color(name)
        shown = "flags-test-privileged"
        assert methods.display_name(shown) == "Shown" + registry.PRIVILEGED_MARK
        assert methods.line_style(shown) == "--" and methods.marker(shown) == "x"
        assert methods.color(shown) == pytest.approx((0x12 / 255, 0x34 / 255, 0x56 / 255))
        agent = agents.make("flags-test-privileged")
        assert (agent.name, agent.recipe, agent.trains, agent.uses_demonstration, agent.privileged) == (
            "flags-test-privileged",
            "he-ng",
            False,
            True,
            True,
        )
        # listing order: the built-ins in the catalogue's, then users' by their order, the rest by name
        assert methods.sort_methods([name, "mrpl", "flags-test-privileged", "zz", "flags-test-ordered"]) == [
            "mrpl",
            "flags-test-ordered",
            "flags-test-privileged",
            name,
            "zz",
        ]
        assert registry.listing_order([name, "zz", "pearl", "mrpl"]) == ["mrpl", "pearl", name, "zz"]
        assert name not in registry.builtin_names()
    finally:
        _unregister(name, "flags-test-privileged", "flags-test-ordered")


def test_what_a_registration_passes_wins_over_the_builtin_styles_only_for_what_it_gives(monkeypatch) -> None:
    assert registry.presentation("he-ng") == {} and methods.marker("he-ng") == "H"
    monkeypatch.setitem(registry._PRESENTATION, "he-ng", {"marker": "v"})  # as an overwrite=True would
    assert methods.marker("he-ng") == "v" and methods.display_name("he-ng") == "HE-NG"


def test_make_hands_the_factory_its_variant_object() -> None:
    seen = []

    def factory(config, *, seed, device, variant):
        seen.append(variant)
        return agents.make("he-ng")

    variant = MRPLVariant(residual=True, protocol="pearl")
    agents.register(
        "variant-test", factory, dataclasses.make_dataclass("V", [], frozen=True), variant=variant
    )
    try:
        agent = agents.make("variant-test")
        assert seen == [variant] and seen[0] is registry.info("variant-test").variant
        assert (agent.name, agent.recipe) == ("variant-test", "variant-test")
    finally:
        _unregister("variant-test")


def test_an_mrpl_agent_takes_only_a_variant_object_of_its_own_kind() -> None:
    from agents.mrpl import MRPLAgent, MRPLConfig

    small = MRPLConfig(policy_hidden=(8,), critic_hidden=(8,), encoder_hidden=(8,))
    made = agents.make("pearl", seed=1, **dataclasses.asdict(small))
    assert (made.name, made.recipe, made.uses_demonstration) == ("pearl", "mrpl-noresi", False)
    assert made.variant == catalogue.row("pearl").variant
    by_object = MRPLAgent(small, variant=MRPLVariant(residual=False, protocol="pearl"), seed=1)
    assert by_object.variant == made.variant
    with pytest.raises(TypeError, match="MRPLVariant"):
        MRPLAgent(small, variant=PrivilegedVariant())
    with pytest.raises(TypeError, match="MRPLVariant"):
        MRPLAgent(small, variant="pearl")  # a name is the registry's business, not the class's


def test_methods_of_one_recipe_must_agree_on_their_trained_model() -> None:
    with pytest.raises(ValueError, match="share recipe 'mrpl' but not their trained model"):
        agents.register(
            "residual-clash",
            "agents.mrpl:MRPLAgent",
            "agents.mrpl:MRPLConfig",
            recipe="mrpl",
            variant=MRPLVariant(residual=False),
        )
    assert "residual-clash" not in agents.names()


def test_a_class_that_declares_a_flag_against_its_registration_is_refused() -> None:
    from agents.baselines import HENGAgent

    class Claims(HENGAgent):
        uses_demonstration = True

    agents.register("claims-test", Claims, dataclasses.make_dataclass("E", [], frozen=True))
    try:
        with pytest.raises(ValueError, match="uses_demonstration.*declare uses_demonstration= in register"):
            agents.make("claims-test")
    finally:
        registry._REGISTRY.pop("claims-test", None)


def test_a_variant_of_another_class_is_refused() -> None:
    from agents.mrpl import MRPLAgent
    from agents.privileged import PrivilegedAgent

    with pytest.raises(TypeError, match="takes a MRPLVariant"):
        MRPLAgent(variant=catalogue.row("oracle").variant)
    with pytest.raises(TypeError, match="takes a PrivilegedVariant"):
        PrivilegedAgent(variant=catalogue.row("pearl").variant)


# --- each built-in method declared once --------------------------------------------------------------

REPO = Path(__file__).resolve().parents[2]
FLAG_ATTRIBUTES = ("recipe", "trains", "uses_demonstration", "privileged", "display_name", "color")


def _sources() -> list[Path]:
    """The package code where a method could be declared: agents/ and benchmark/ (not profiles, tests)."""
    return sorted(p for d in ("agents", "benchmark") for p in (REPO / d).rglob("*.py"))


def _register_calls(tree: ast.AST) -> list[ast.Call]:
    def is_register(func: ast.expr) -> bool:
        return (isinstance(func, ast.Name) and func.id == "register") or (
            isinstance(func, ast.Attribute) and func.attr == "register"
        )

    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and is_register(n.func)]


CATALOGUE = REPO / "agents" / "catalogue.py"
STYLES = REPO / "benchmark" / "analysis" / "methods.py"


def test_each_builtin_method_is_declared_in_exactly_one_catalogue_row() -> None:
    import importlib

    builtins = registry.builtin_names()
    assert set(BUILTINS) | {"he-probe", "he-spiral"} <= set(builtins)
    assert builtins == [row.name for row in catalogue.BUILTINS]  # listing order = row order
    assert len(set(builtins)) == len(builtins)
    for row in catalogue.BUILTINS:
        declared = registry.info(row.name)
        assert declared.builtin and (declared.recipe, declared.variant) == (
            row.recipe or row.name,
            row.variant,
        )
        assert tuple(getattr(declared, f) for f in registry.FLAGS) == tuple(
            getattr(row, f) for f in registry.FLAGS
        )
        assert isinstance(registry._entry(row.name).factory, str)  # imported on first use
        module, _, cls = row.factory.partition(":")
        tree = ast.parse((REPO / (module.replace(".", "/") + ".py")).read_text())
        assert cls in {n.name for n in tree.body if isinstance(n, ast.ClassDef)}, row.factory
        assert registry.config_class(row.name) is getattr(
            importlib.import_module(module), row.config.split(":")[1]
        )
    # no package module registers a built-in, and no method module asks the registry anything
    for path in _sources():
        tree = ast.parse(path.read_text())
        for call in _register_calls(tree):
            first = call.args[0] if call.args else None
            assert not (isinstance(first, ast.Constant) and first.value in builtins), (
                f"{path.name} registers the built-in {first.value}; it belongs in agents/catalogue.py"
            )
    for module in {row.factory.partition(":")[0] for row in catalogue.BUILTINS}:
        text = (REPO / (module.replace(".", "/") + ".py")).read_text()
        assert "registry" not in text, f"{module} refers to the registry"


def test_the_presentation_layer_styles_every_builtin_and_declares_nothing_else() -> None:
    assert set(methods.STYLES) == set(registry.builtin_names())
    for name, style in methods.STYLES.items():
        assert set(style) <= set(registry.PRESENTATION) - {"order"}, name
        assert registry.presentation(name) == {}, name
    assert methods.METHODS == tuple(registry.builtin_names())
    assert methods.sort_methods(reversed(methods.METHODS)) == list(methods.METHODS)


def test_no_class_or_table_declares_a_methods_flags_outside_the_catalogue() -> None:
    builtins = set(registry.builtin_names())
    for path in _sources():
        if path == CATALOGUE:  # the one declaration
            continue
        tree = ast.parse(path.read_text())
        for cls in (n for n in ast.walk(tree) if isinstance(n, ast.ClassDef)):
            for node in cls.body:
                if not isinstance(node, ast.Assign | ast.AnnAssign) or node.value is None:
                    continue
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                named = {t.id for t in targets if isinstance(t, ast.Name)}
                assert not named & set(FLAG_ATTRIBUTES), (
                    f"{path.name}: class {cls.name} declares {named & set(FLAG_ATTRIBUTES)}; "
                    f"a method's flags belong in its registration"
                )
        # A per-method table (names, colours, flags) covers many methods; a few named methods with
        # something of a figure's or a claim's own (the two readings of MRPL) are not declarations.
        # The presentation layer's STYLES is the one table of how methods are shown (checked above
        # to hold nothing else).
        for table in (n for n in ast.walk(tree) if isinstance(n, ast.Dict)):
            keyed = {k.value for k in table.keys if isinstance(k, ast.Constant) and k.value in builtins}
            if path == STYLES and keyed == builtins:
                continue
            assert len(keyed) < 4, f"{path.name}: a table keyed by method names {sorted(keyed)}"


def test_the_catalogue_picks_methods_by_their_rows():
    """What the tools pick by role, flags and variant (``catalogue.matching`` / ``only``), and the
    zero-trial baselines they measure: baselines that learn nothing."""
    assert catalogue.matching(lambda r: r.role == "bracket" and r.recipe == r.name) == [
        "mrpl-privileged",
        "oracle",
    ]
    assert catalogue.only(lambda r: r.name == "maml") == "maml"
    with pytest.raises(LookupError, match="2 built-in methods"):
        catalogue.only(lambda r: r.role == "bracket" and r.recipe == r.name)
    for name in catalogue.ZERO_TRIAL_BASELINES:
        assert catalogue.row(name).role == "baseline" and not catalogue.row(name).trains
