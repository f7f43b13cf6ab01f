"""What a cell is: its identity, the settings its results depend on, and the content of config.json.

A :class:`CellSpec` is everything a worker needs to run one cell, and picklable (the backends send
it to other processes and hosts), so it holds no open resources. Its ``config`` is what the
results depend on and nothing else: the run settings a cell's adaptation uses, and, for a cell
that uses a trained model, those that trained it, as each ``RunConfig`` field declares
(``benchmark.config.run_setting``). Settings that cannot change a result (threads of the
simulation, checkpoint spacing) stay out, so changing them never invalidates finished cells.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from benchmark import store
from benchmark.config import RunConfig, results_settings
from benchmark.runner.seeds import CellSeeds
from benchmark.store import CellId


@dataclass(frozen=True)
class CellSpec:
    """Everything a worker needs to run one cell (picklable, no open resources)."""

    cell: CellId
    profile_dir: str
    run: RunConfig
    settings: Any | None
    """The method's config object, built once by the grid (None for a method without settings)."""
    recipe: str | None
    """The recipe whose trained model this cell uses; None for methods that learn nothing."""
    trains: bool
    """True in the ``sim`` cell of a recipe's owner: the one cell that meta-trains the recipe."""
    evaluated: dict[str, Any] = field(default_factory=dict)
    """Owner cells: the evaluated methods of the recipe (every method sharing it), each with its
    config, for periodic evaluation during training."""
    owner: CellId | None = None
    """The cell whose final checkpoint this cell loads (None for owners and baselines)."""
    config: dict[str, Any] = field(default_factory=dict)
    """The content of config.json: what the results depend on."""
    code: dict[str, Any] = field(default_factory=dict)
    """Git commit and dirty flag of the code, taken once by the driver (for the manifest)."""

    @property
    def folder(self) -> Path:
        return store.cell_dir(Path(self.profile_dir), self.cell)

    @property
    def deps(self) -> tuple[CellId, ...]:
        return (self.owner,) if self.owner is not None else ()

    @property
    def seeds(self) -> CellSeeds:
        """Every seed the cell hands out: derived from its identity and recipe (``CellSeeds.of``),
        so no stored copy can disagree with them."""
        return CellSeeds.of(self.cell.seed, self.cell.suite, self.cell.method, self.recipe)

    @property
    def seed(self) -> int:
        """The cell's own seed (``seeds.cell``)."""
        return self.seeds.cell


def cell_config(
    cell: CellId,
    run: RunConfig,
    method_config: dict[str, Any],
    recipe: str | None,
    recipe_config: dict[str, Any] | None,
) -> dict[str, Any]:
    """The content of config.json: the cell's identity, the run settings its results depend on,
    its method config and, for a method that loads a trained model, the config that trained it."""
    settings = asdict(run)
    seeds = CellSeeds.of(cell.seed, cell.suite, cell.method, recipe)
    config: dict[str, Any] = {
        "suite": cell.suite,
        "method": cell.method,
        "seed": cell.seed,
        "cell_seed": seeds.cell,
        "run": {name: settings[name] for name in results_settings(type(run), recipe is not None)},
        "method_config": method_config,
        "recipe": recipe,
    }
    if recipe is not None:
        config["training_seed"] = seeds.training
        config["recipe_config"] = recipe_config
    from tasks import suites as task_suites  # the task suites import MuJoCo: only when a cell is built

    suite = task_suites.info(cell.suite)
    config["reward"] = suite.reward  # the reward reading: a cell made under another one is stale
    config["episode_end"] = suite.episode_end  # the episode-end reading: likewise
    grasp = suite.grasp
    if grasp is not None:  # a pegs cell records which grasp error it ran (the analysis reads it)
        config["grasp"] = grasp
    return config
