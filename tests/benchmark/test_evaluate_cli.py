"""``python -m benchmark evaluate``: a plain policy scored on a suite from the command line."""

from __future__ import annotations

import pytest

from benchmark.cli import main
from tasks import suites
from tasks.controllers import HandEngineeredPolicy
from tasks.evaluate import evaluate


def test_evaluate_prints_what_the_library_call_returns(capsys):
    code = main(
        [
            "evaluate",
            "--policy",
            "tasks.controllers:HandEngineeredPolicy",
            "--suite",
            "pegs14",
            "--episodes",
            "1",
            "--seed",
            "3",
        ]
    )
    assert code == 0
    expected = evaluate(HandEngineeredPolicy(), suites.load("pegs14", "test", 0), episodes=1, seed=3)
    assert capsys.readouterr().out.strip() == str(expected).strip()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--policy", "no-colon"], "MODULE:NAME"),
        (["--policy", "tasks.controllers:Missing"], "cannot import"),
        (["--policy", "tasks.controllers:pi_h"], "without arguments"),
        (["--policy", "tasks.controllers:HandEngineeredPolicy", "--suite", "nowhere"], "unknown suite"),
        (["--policy", "tasks.controllers:HandEngineeredPolicy", "--episodes", "0"], "positive"),
        (["--policy", "builtins:object"], "made a object, which has no reset or act: a tasks.policy.Policy"),
    ],
)
def test_bad_evaluate_requests_are_one_line_errors(capsys, args, message):
    assert main(["evaluate", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_the_top_level_help_names_every_command():
    from benchmark.cli import COMMANDS, build_parser

    description = build_parser().description
    assert all(name in description for name in COMMANDS), description
