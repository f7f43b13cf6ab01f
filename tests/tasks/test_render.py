"""Headless rendering: a PNG snapshot and a short video of an episode."""

import imageio.v2 as imageio
import numpy as np
import pytest
from PIL import Image

from tasks import controllers, render, suites
from tasks.env import PegInHoleEnv, TaskSpec


def test_snapshot_is_a_png_that_shows_the_scene(tmp_path):
    env = suites.load("pegs14").env(10)
    env.reset()
    path = render.snapshot(env, tmp_path / "gear.png", width=160, height=120)
    img = imageio.imread(path)
    assert img.shape == (120, 160, 3)
    assert img.std() > 10  # not a blank frame
    top = render.frame(env, "top", 160, 120)
    assert not np.array_equal(top, img)


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_episode_video_has_one_frame_per_step(tmp_path, suffix):
    spec = suites.load("sim", "test").spec(40)
    env = PegInHoleEnv(TaskSpec(spec.peg, spec.label, spec.hole_error, max_steps=10), 0)
    # Moving up 2 mm a step never inserts: 10 steps, each frame different from the last.
    path = render.episode_video(
        env,
        lambda obs, k: np.array([0.0, 0.0, controllers.ACTION_LIMIT]),
        tmp_path / f"ep{suffix}",
        width=96,
        height=64,
    )
    if suffix == ".gif":
        frames = Image.open(path).n_frames
    else:
        frames = imageio.get_reader(path, format="FFMPEG").count_frames()
    assert frames == 11


def test_bad_render_requests_are_refused(tmp_path):
    env = suites.load("sim", "test").env(40)
    env.reset()
    with pytest.raises(ValueError, match="unknown camera"):
        render.frame(env, "front")
    with pytest.raises(ValueError, match="mp4 or .gif"):
        render.episode_video(env, lambda o, k: o * 0, tmp_path / "x.avi")
