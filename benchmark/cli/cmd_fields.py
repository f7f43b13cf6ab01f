"""``fields``: every setting of the run or of a method, with the value a profile gives it and its help."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from benchmark.cli.common import import_user_modules
from benchmark.config import ConfigError, RunConfig, field_help, load_profile, method_config


def toml_value(value: Any) -> str:
    """``value`` as it would be written in a profile or after ``--set`` (TOML syntax)."""
    if value is None:
        return "(none)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _defaults(cls: type) -> dict[str, Any]:
    return {
        f.name: f.default if f.default is not dataclasses.MISSING else f.default_factory()
        for f in dataclasses.fields(cls)
    }


def cmd_fields(args: argparse.Namespace) -> int:
    """Every setting of the run or of a method with the value the profile gives it, and its help."""
    imports = tuple(args.imports) if args.imports else None
    profile = load_profile(args.profile, args.overrides, imports=imports)
    import_user_modules(profile.run.imports)
    if args.method is None:
        cls, prefix = RunConfig, "run"
        values = {f.name: getattr(profile.run, f.name) for f in dataclasses.fields(RunConfig)}
    else:
        from agents import registry

        if args.method not in registry.names():
            raise ConfigError(f"unknown method {args.method!r} (known: {', '.join(registry.names())})")
        cls, prefix = registry.config_class(args.method), f"methods.{args.method}"
        if cls is None or not dataclasses.fields(cls):
            print(f"{args.method} has no settings")
            return 0
        values = method_config(profile, args.method)
    defaults = _defaults(cls)
    print(
        f"# {prefix} settings of profile {profile.name} (what run --profile {args.profile} uses); "
        f"'# default' marks the built-in value where the profile sets another"
    )
    for name, text in field_help(cls).items():
        line = f"{prefix}.{name} = {toml_value(values[name])}"
        if toml_value(values[name]) != toml_value(defaults[name]):
            line += f"  # default {toml_value(defaults[name])}"
        print(f"{line}\n    {text}")
    return 0
