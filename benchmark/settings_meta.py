"""What a settings dataclass says about its fields, read by ``benchmark.config`` and the CLI: each
:class:`~benchmark.config.RunConfig` field's declaration of the results it shapes (:func:`run_setting`,
:func:`results_settings`) and any dataclass field's docstring, its ``--help`` text (:func:`field_help`).
``benchmark.config`` re-exports all of them."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
from dataclasses import field
from typing import Any

SHAPES_RESULTS = "shapes_results"
"""The metadata key of every :class:`RunConfig` field: which results the field's value shapes."""
ADAPTATION = "adaptation"
"""Shapes every cell's results (its adaptation): recorded in every cell's config.json."""
TRAINING = "training"
"""Shapes a trained model: recorded in the config.json of every cell that trains or loads one."""


def run_setting(default: Any, *, shapes: tuple[str, ...]) -> Any:
    """A :class:`RunConfig` field with its ``default`` and what it ``shapes`` (``ADAPTATION``,
    ``TRAINING``, both, or ``()``: nothing, like the threads of the simulation).

    What a field shapes decides whether config.json records it, and so whether a change of it
    makes a finished cell stale (``benchmark.store.check_config`` refuses a finished cell whose
    config.json differs): a field must say, so that a new one is never left out silently.
    """
    unknown = set(shapes) - {ADAPTATION, TRAINING}
    if unknown:
        raise ValueError(f"unknown results a run setting shapes: {sorted(unknown)}")
    return field(default=default, metadata={SHAPES_RESULTS: tuple(shapes)})


def results_settings(run_class: type, uses_model: bool) -> list[str]:
    """The run settings a cell's results depend on, by name in sorted order: those that shape
    adaptation and, for a cell that trains or loads a model (``uses_model``), those that shape the
    model; read from the fields' :data:`SHAPES_RESULTS` metadata (:func:`run_setting`)."""
    wanted = {ADAPTATION, TRAINING} if uses_model else {ADAPTATION}
    names = []
    for item in dataclasses.fields(run_class):
        if SHAPES_RESULTS not in item.metadata:
            raise TypeError(f"run setting {item.name} does not say what it shapes (use run_setting)")
        if wanted & set(item.metadata[SHAPES_RESULTS]):
            names.append(item.name)
    return sorted(names)


def field_help(cls: type) -> dict[str, str]:
    """The docstring of every field of dataclass ``cls``: the string literal written after it.

    Read from the source with ``ast`` because Python keeps no attribute docstrings at run time.
    Inherited fields are looked up in the base classes. Fields without one get an empty string.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        node = ast.parse(source).body[0]
        if not isinstance(node, ast.ClassDef):
            continue
        body = node.body
        for stmt, after in zip(body, body[1:] + [None], strict=True):
            if (
                isinstance(stmt, ast.AnnAssign)
                and isinstance(stmt.target, ast.Name)
                and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)
            ):
                docs[stmt.target.id] = " ".join(after.value.value.split())
    return {f.name: docs.get(f.name, "") for f in dataclasses.fields(cls)}
