"""Each runtime setting has one default (``tasks.runtime.DEFAULT_RUNTIME``) that every caller takes."""

import dataclasses
import inspect

from agents import registry
from agents.baselines import HENGAgent
from benchmark.cli import build_parser
from benchmark.config import RunConfig
from benchmark.runner import render_trial, sessions
from tasks import rollout, suites
from tasks.runtime import DEFAULT_RUNTIME, Runtime


def _default(function, name):
    return inspect.signature(function).parameters[name].default


def test_every_caller_takes_the_one_default():
    assert DEFAULT_RUNTIME == Runtime()
    run = RunConfig()
    for field in dataclasses.fields(Runtime):
        assert getattr(run, field.name) == getattr(DEFAULT_RUNTIME, field.name), field.name
    threads = [
        _default(rollout.RolloutSampler, "threads"),
        _default(rollout.run_episodes, "threads"),
        _default(suites.Suite.sampler, "threads"),
        _default(sessions.Session, "threads"),
        _default(sessions.adaptation_session, "threads"),
    ]
    assert threads == [DEFAULT_RUNTIME.sim_threads] * len(threads)
    devices = [
        _default(registry.make, "device"),
        _default(render_trial.render_policy, "device"),
        _default(HENGAgent, "device"),
    ]
    assert devices == [DEFAULT_RUNTIME.device] * len(devices)
    rendered = build_parser().parse_args(["render", "--out", "x.png"])
    assert rendered.device == DEFAULT_RUNTIME.device
