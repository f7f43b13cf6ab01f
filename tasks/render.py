"""Headless pictures of a task: a PNG snapshot of an env, and a short video (mp4 or gif) of an episode.

Uses MuJoCo's offscreen renderer through dm_control's ``Physics.render`` (``MUJOCO_GL=egl`` is
the package default). Videos record one frame per env step plus the first state; a 50-step
episode at 10 fps is a 5 s clip.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from tasks.env import PegInHoleEnv

CAMERAS = ("side", "top")


def frame(env: PegInHoleEnv, camera: str = "side", width: int = 320, height: int = 240) -> np.ndarray:
    """The current state of ``env`` as an (height, width, 3) uint8 image."""
    if camera not in CAMERAS:
        raise ValueError(f"unknown camera {camera!r}; known: {', '.join(CAMERAS)}")
    if width < 1 or height < 1:
        raise ValueError(f"image size must be positive, got {width}x{height}")
    return env.physics.render(height=height, width=width, camera_id=camera)


def snapshot(
    env: PegInHoleEnv, path: str | Path, camera: str = "side", width: int = 320, height: int = 240
) -> Path:
    """Write the current state of ``env`` as a PNG to ``path``; returns the path."""
    path = Path(path)
    imageio.imwrite(path, frame(env, camera, width, height), format="png")
    return path


def episode_video(
    env: PegInHoleEnv,
    act: Callable[[np.ndarray, int], np.ndarray],
    path: str | Path,
    camera: str = "side",
    fps: int = 10,
    width: int = 320,
    height: int = 240,
) -> Path:
    """Run one episode of ``env`` with ``act(state, step)`` and write it as .mp4 or .gif to ``path``."""
    path = Path(path)
    if path.suffix not in (".mp4", ".gif"):
        raise ValueError(f"video path must end in .mp4 or .gif, got {path.name!r}")
    ts = env.reset()
    frames = [frame(env, camera, width, height)]
    step = 0
    while not ts.last():
        ts = env.step(act(ts.observation["state"], step))
        frames.append(frame(env, camera, width, height))
        step += 1
    if path.suffix == ".gif":
        imageio.mimsave(path, frames, format="gif", duration=1.0 / fps)
    else:
        imageio.mimsave(path, frames, fps=fps, macro_block_size=16)
    return path
