"""float32 by default on every CPU: bfloat16 only where a profile or ``--set`` asks for it.

The shipped reference was made in float32; a profile that chose bfloat16 on CPUs with native bf16
units would give other bits there. The CPU probe is patched to say "native bf16" so that these
tests check the choice on any machine, including the ones without such units.
"""

from __future__ import annotations

import pytest

from agents import precision
from benchmark.cli import main
from benchmark.config import load_profile
from benchmark.runner.grid import planned_method

PROFILES = ("default", "smoke")
"""The default profile (which made the shipped reference) and the smoke profile (the tests' run)."""


@pytest.fixture
def native_bf16_cpu(monkeypatch: pytest.MonkeyPatch) -> None:
    """This process believes its CPU has AMX / AVX512-BF16 units."""
    monkeypatch.setattr(precision, "cpu_has_native_bf16", lambda *args: True)


def amp_methods(profile_name: str) -> list[str]:
    """The profile's methods whose settings have a precision switch (the MRPL family)."""
    profile = load_profile(profile_name)
    names = [m for m in profile.run.methods if hasattr(planned_method(profile, m).settings, "amp_bf16")]
    assert names, f"profile {profile_name} runs no method with amp_bf16"
    return names


def test_the_probe_patch_takes_effect(native_bf16_cpu: None) -> None:
    assert precision.resolve_amp(None, "cpu") is True


@pytest.mark.parametrize("profile_name", PROFILES)
def test_profiles_run_float32_on_a_native_bf16_cpu(native_bf16_cpu: None, profile_name: str) -> None:
    profile = load_profile(profile_name)
    for method in amp_methods(profile_name):
        planned = planned_method(profile, method)
        assert planned.settings.amp_bf16 is False, method
        assert planned.config["amp_bf16"] is False, f"{method}: config.json would not record false"


def test_bf16_is_an_explicit_choice(native_bf16_cpu: None) -> None:
    profile = load_profile("default", ["methods.mrpl.amp_bf16=true"])
    assert planned_method(profile, "mrpl").settings.amp_bf16 is True
    recipe = planned_method(profile, "mrpl").recipe
    others = [m for m in amp_methods("default") if planned_method(profile, m).recipe != recipe]
    assert others, "no other recipe of the MRPL family to compare with"
    assert [planned_method(profile, m).settings.amp_bf16 for m in others] == [False] * len(others)


def test_fields_show_float32_on_a_native_bf16_cpu(
    native_bf16_cpu: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["fields", "mrpl", "--profile", "default"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "methods.mrpl.amp_bf16 = false" in lines
    help_text = lines[lines.index("methods.mrpl.amp_bf16 = false") + 1]
    assert "False (the default): float32" in help_text
