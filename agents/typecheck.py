"""Checking configuration values against their dataclass field types, and building the dataclass.

One checker and one builder serve the registry (method configs built from ``make(name,
**overrides)``) and the runner (profiles and ``--set`` overrides), so a value is accepted or
refused the same way, with the same one-line message, wherever it comes from. Nothing is
converted except an integer where a float is expected and a list where a tuple is: the string "3"
for an integer field, or 2.5 for one, is an error naming the field. A float must be finite: NaN
or infinity in a setting is never meant (a learning rate of ``nan`` only fails later, in
training), and NaN would also make the recorded config differ from itself (``nan != nan``), so no
rerun could ever match it.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def checked(value: Any, hint: Any, where: str, error: type[Exception] = TypeError) -> Any:
    """``value`` checked against type ``hint`` (int, float, bool, str, Literal, optionals, tuples,
    lists); raises ``error`` with a message that starts with ``where``."""
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            raise error(f"{where} must be one of {list(typing.get_args(hint))}, got {value!r}")
        return value
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None and len(options) < len(typing.get_args(hint)):
            return None
        errors = []
        for option in options:
            try:
                return checked(value, option, where, error)
            except error as err:
                errors.append(err)
        raise errors[0] if errors else error(f"{where}: unsupported type {hint}")
    if origin in (tuple, list, Sequence):
        if not isinstance(value, list | tuple):
            raise error(f"{where} must be a list, got {value!r}")
        args = typing.get_args(hint)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise error(f"{where} must have {len(args)} entries, got {len(value)}")
            pairs = enumerate(zip(value, args, strict=True))
            items = [checked(v, a, f"{where}[{i}]", error) for i, (v, a) in pairs]
        else:
            inner = args[0] if args else Any
            items = [checked(v, inner, f"{where}[{i}]", error) for i, v in enumerate(value)]
        return tuple(items) if origin is not list else items
    if hint is Any:
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise error(f"{where} must be true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise error(f"{where} must be an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise error(f"{where} must be a number, got {value!r}")
        try:
            number = float(value)
        except OverflowError:  # an integer beyond the float range
            number = math.inf
        if not math.isfinite(number):
            raise error(f"{where} must be a finite number, got {value!r}")
        return number
    if hint is str:
        if not isinstance(value, str):
            raise error(f"{where} must be a string, got {value!r}")
        return value
    if isinstance(hint, type) and isinstance(value, hint):
        return value
    raise error(f"{where} has a type that cannot be set from a configuration ({hint}), got {value!r}")


def build(
    cls: type,
    values: Mapping[str, Any],
    where: str,
    error: type[Exception] = TypeError,
    *,
    unknown: Callable[[list[str], list[str]], Exception] | None = None,
    wrap: bool = True,
) -> Any:
    """An instance of dataclass ``cls`` from ``values``, every key a field and every value checked.

    Unknown keys fail first, before any value is checked: with ``unknown(keys, fields)`` when
    given, else with ``error`` naming the first. Values fail through :func:`checked` as
    ``where.field ...``. With ``wrap``, a ValueError or TypeError raised by the class itself (its
    ``__post_init__``) becomes ``error("where: ...")``, so that the caller catches one type;
    without it, the class's own error passes through unchanged.
    """
    fields = [f.name for f in dataclasses.fields(cls) if f.init]
    extra = [key for key in values if key not in fields]
    if extra:
        if unknown is not None:
            raise unknown(extra, fields)
        raise error(f"unknown field {where}.{extra[0]} (known: {', '.join(sorted(fields))})")
    hints = typing.get_type_hints(cls)
    kwargs = {key: checked(value, hints[key], f"{where}.{key}", error) for key, value in values.items()}
    if not wrap:
        return cls(**kwargs)
    try:
        return cls(**kwargs)
    except error:
        raise
    except (ValueError, TypeError) as err:
        raise error(f"{where}: {err}") from None
