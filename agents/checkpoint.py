"""What an agent's checkpoint holds, declared once: its state dict and its loading both follow it.

An agent lists its checkpoint as :class:`Part`\\ s, each a key of the state dict, the attribute the
value is read from and restored into, and its :class:`Kind` (how such a value is kept as tensors,
numbers, strings, lists and dicts, which ``torch.load(..., weights_only=True)`` reads back, and how
it is restored). :func:`save` and :func:`load` walk that one list, so a value saved is a value
restored: a resume continues bit-identically only if every part of the agent's state is declared,
and declaring it is the one thing to do for a new part. What is checked on loading beyond the parts
(the recipe, the network shapes) stays with each agent.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch


@dataclass(frozen=True)
class Kind:
    """How one kind of value is kept: ``save(value) -> stored`` and ``load(current, stored) -> value``
    (the value to set, ``current`` itself for an object restored in place)."""

    save: Callable[[Any], Any]
    load: Callable[[Any, Any], Any]


def _load_in_place(current: Any, stored: Any) -> Any:
    current.load_state_dict(stored)
    return current


def _set_numpy_state(current: np.random.Generator, stored: Any) -> np.random.Generator:
    current.bit_generator.state = stored
    return current


def _set_torch_state(current: torch.Generator, stored: Any) -> torch.Generator:
    current.set_state(stored)
    return current


STATEFUL = Kind(lambda value: value.state_dict(), _load_in_place)
"""An object with its own ``state_dict`` and ``load_state_dict`` (networks' learner, a replay buffer)."""
NUMPY_GENERATOR = Kind(lambda value: value.bit_generator.state, _set_numpy_state)
"""A ``numpy.random.Generator``: its bit generator's state."""
TORCH_GENERATOR = Kind(lambda value: value.get_state(), _set_torch_state)
"""A ``torch.Generator``: its state tensor."""


def _copy_into(current: torch.Tensor, stored: torch.Tensor) -> torch.Tensor:
    with torch.no_grad():
        current.copy_(stored)
    return current


TENSOR = Kind(lambda value: value.detach().clone(), _copy_into)
"""A tensor (a learned parameter outside a module): copied back in place, so optimisers keep it."""
INT = Kind(lambda value: value, lambda current, stored: int(stored))
"""A counter."""
BOOL = Kind(lambda value: value, lambda current, stored: bool(stored))
"""A flag."""
ARRAYS_BY_TASK = Kind(
    lambda value: {int(t): torch.from_numpy(v.copy()) for t, v in value.items()},
    lambda current, stored: {int(t): v.numpy().astype(float, copy=True) for t, v in stored.items()},
)
"""A float array per task id (kept as tensors, restored as float64 arrays)."""

REQUIRED = object()
"""``Part.missing`` of a part every checkpoint holds."""


@dataclass(frozen=True)
class Part:
    """One entry of a checkpoint: ``key`` in the state dict, ``attribute`` of the agent, its kind."""

    key: str
    attribute: str
    kind: Kind
    missing: Any = REQUIRED
    """What a checkpoint written before this part existed stands for it (loaded as if stored)."""


def save(agent: Any, parts: Sequence[Part]) -> dict[str, Any]:
    """The state dict entries of ``parts``, in their order."""
    return {part.key: part.kind.save(getattr(agent, part.attribute)) for part in parts}


def load(agent: Any, parts: Sequence[Part], state: dict[str, Any]) -> None:
    """Restore every part of ``parts`` from ``state``; a required part it lacks is a KeyError."""
    for part in parts:
        if part.key in state:
            stored = state[part.key]
        elif part.missing is not REQUIRED:
            stored = part.missing
        else:
            raise KeyError(f"{type(agent).__name__} checkpoint lacks {part.key!r}")
        setattr(agent, part.attribute, part.kind.load(getattr(agent, part.attribute), stored))
