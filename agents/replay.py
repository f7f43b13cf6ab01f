"""Per-task replay buffers: Algorithm 1's B_rl (all transitions) and B_c (recent ones).

One ``TaskReplay`` holds one buffer per task, as rows of ``ROW_DIM`` float32 columns (see
``COLUMNS``). Rows are kept in metres, exactly as the tasks produced them; normalisation for the
networks happens on the device, in the update. Sampling takes an explicit ``numpy`` generator so
that training is reproducible and resumable; ``state_dict`` holds only tensors and plain ints
(loadable with ``torch.load(weights_only=True)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

COLUMNS: dict[str, slice] = {
    "obs": slice(0, 3),
    "action": slice(3, 6),  # the agent's own action: u = u' - pi_H(s, t) for residual agents
    "reward": slice(6, 7),
    "next_obs": slice(7, 10),
    "done": slice(10, 11),  # 1 where the episode ended in a terminal state (``Trajectory.terminals``)
    "base": slice(11, 14),  # pi_H(s, t) that was added to the action (zeros without residual)
}
"""Column layout of a stored transition."""
ROW_DIM = 14
"""Number of float32 columns of a stored transition."""
CONTEXT = slice(0, 10)
"""The (s, u, r, s') columns that form a context transition for the encoder."""


class TaskReplay:
    """A growable ring buffer per task id; the oldest rows are overwritten once ``capacity`` is full."""

    def __init__(self, capacity: int) -> None:
        if capacity <= 0:
            raise ValueError(f"replay capacity must be positive, got {capacity}")
        self.capacity = capacity
        self._rows: dict[int, np.ndarray] = {}
        self._size: dict[int, int] = {}
        self._next: dict[int, int] = {}

    def size(self, task_id: int) -> int:
        return self._size.get(task_id, 0)

    def add(self, task_id: int, rows: np.ndarray) -> None:
        """Append (n, ROW_DIM) rows to the buffer of ``task_id``."""
        rows = np.asarray(rows, dtype=np.float32)
        if rows.ndim != 2 or rows.shape[1] != ROW_DIM:
            raise ValueError(f"replay rows must have shape (n, {ROW_DIM}), got {rows.shape}")
        if len(rows) > self.capacity:
            rows = rows[-self.capacity :]
        buf = self._rows.get(task_id)
        size, nxt = self._size.get(task_id, 0), self._next.get(task_id, 0)
        if buf is None or (len(buf) < self.capacity and size + len(rows) > len(buf)):
            new_len = min(self.capacity, max(1024, 2 * (size + len(rows))))
            grown = np.zeros((new_len, ROW_DIM), dtype=np.float32)
            if buf is not None:
                grown[:size] = buf[:size]
            buf = self._rows[task_id] = grown
        n = len(rows)
        end = nxt + n
        if end <= len(buf):
            buf[nxt:end] = rows
        else:  # wrap around (only once the buffer has reached capacity)
            first = len(buf) - nxt
            buf[nxt:] = rows[:first]
            buf[: n - first] = rows[first:]
        self._size[task_id] = min(self.capacity, size + n)
        self._next[task_id] = end % self.capacity if len(buf) == self.capacity else end

    def clear(self, task_id: int) -> None:
        self._size[task_id] = 0
        self._next[task_id] = 0

    def rows(self, task_id: int) -> np.ndarray:
        """Every stored row of a task (a view, in no particular order once the ring has wrapped)."""
        buf = self._rows.get(task_id)
        return np.zeros((0, ROW_DIM), np.float32) if buf is None else buf[: self.size(task_id)]

    def sample(self, task_ids: Sequence[int], batch: int, rng: np.random.Generator) -> np.ndarray:
        """(len(task_ids), batch, ROW_DIM): rows drawn uniformly with replacement from each task."""
        sizes = np.array([self.size(t) for t in task_ids])
        if np.any(sizes == 0):
            empty = [t for t, s in zip(task_ids, sizes, strict=True) if s == 0]
            raise ValueError(f"cannot sample from empty replay buffers of tasks {empty}")
        index = rng.integers(0, sizes[:, None], size=(len(task_ids), batch))
        return np.stack([self._rows[t][i] for t, i in zip(task_ids, index, strict=True)])

    def state_dict(self) -> dict[str, Any]:
        tasks = sorted(t for t in self._rows if self.size(t) > 0)
        return {
            "capacity": self.capacity,
            "tasks": tasks,
            "rows": [torch.from_numpy(self.rows(t).copy()) for t in tasks],
            "next": [self._next[t] for t in tasks],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.capacity = int(state["capacity"])
        self._rows, self._size, self._next = {}, {}, {}
        for task, rows, nxt in zip(state["tasks"], state["rows"], state["next"], strict=True):
            array = rows.numpy().astype(np.float32, copy=True)
            buf = np.zeros(
                (max(len(array), 1024) if len(array) < self.capacity else self.capacity, ROW_DIM), np.float32
            )
            buf = buf[: min(len(buf), self.capacity)]
            buf[: len(array)] = array
            self._rows[int(task)] = buf
            self._size[int(task)] = len(array)
            self._next[int(task)] = int(nxt)
