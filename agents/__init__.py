"""Every method of the benchmark behind one interface, and the registry that names them.

    import agents
    agent = agents.make("mrpl", seed=0, num_train_steps_per_itr=250)   # config overrides by name
    agents.names()          # ['he-dg', 'he-ng', 'maml', 'mrpl', ..., 'random-search']
    agents.recipe_of("mrpl-nodemo")   # 'mrpl': shares the trained model of 'mrpl'

Registering your own method (from your own code, without editing this package): one module, one
``register`` call that declares everything the runner needs (and, optionally, how figures show it:
``display_name``, ``color``, ``marker``, ``line_style``, ``order``, stored for
``benchmark.analysis.methods``)::

    from dataclasses import dataclass

    import numpy as np

    import agents
    from agents.interface import Adapter, Agent
    from tasks.controllers import ACTION_LIMIT, pi_h


    @dataclass(frozen=True)
    class NudgeConfig:
        gain: float = 0.5
        \"\"\"Fraction of the demonstration's final offset added to the P controller's goal.\"\"\"


    class NudgePolicy:
        def __init__(self, goal):
            self.goal = goal

        def reset(self, task_ids):
            pass

        def act(self, obs, step):
            return np.clip(pi_h(obs, step, self.goal), -ACTION_LIMIT, ACTION_LIMIT)


    class NudgeAdapter(Adapter):
        def __init__(self, goal):
            self.goal = goal

        def policy(self):
            return NudgePolicy(self.goal)

        def observe(self, trial):
            if not trial.succeeded:  # learn a little from every failed trial
                self.goal = self.goal + 0.5 * (trial.next_obs[-1] - self.goal) * [1, 1, 0]


    class NudgeAgent(Agent):
        def __init__(self, config, *, seed=0, device="cpu"):
            self.config = config

        def train_iteration(self, sampler):
            return {}

        def adapter(self, task_id, demonstration):
            return NudgeAdapter(self.config.gain * demonstration.next_obs[-1])

        def state_dict(self):
            return {}

        def load_state_dict(self, state):
            pass


    agents.register(
        "nudge",
        NudgeAgent,
        NudgeConfig,  # recipe defaults to the name
        trains=False,  # nothing to meta-train
        uses_demonstration=True,  # the adapter reads the demonstration
        display_name="Nudge",
        color="#8c564b",
        marker="X",
    )
    agent = agents.make("nudge", seed=0, gain=0.8)

``docs/adding_a_method.md`` walks through the same example and what the runner does with it.
Modules: ``interface`` (the seams), ``registry``, ``catalogue`` (the built-in methods, one row
each, as data), ``variants`` (their variant settings), ``mrpl`` (+ ``mrpl_learner``, ``networks``,
``replay``), ``privileged``, ``demogoal``, ``baselines``, ``probe_baselines``, ``maml``. The method
modules register nothing: the registry reads the catalogue and imports a method's module the first
time that method is made, so ``import agents`` imports no torch.
"""

from agents.interface import Adapter, Agent, Sampler
from agents.registry import build_config, config_class, make, names, recipe_of, register

__all__ = [
    "Adapter",
    "Agent",
    "Sampler",
    "build_config",
    "config_class",
    "make",
    "names",
    "recipe_of",
    "register",
]
