"""Static BEV picture: file, size, not blank, and what it draws where."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
sys.path.insert(0, str(Path(__file__).parent))   # the synthetic run lives in test_rerun.py

from test_rerun import WALL, synthetic_run  # noqa: E402


@pytest.fixture(scope="module")
def run():
    return synthetic_run(n_frames=25)


def read_png(path):
    import matplotlib.image as mpimg

    return mpimg.imread(path)


def test_png_size_and_not_blank(run, tmp_path):
    from sim.viz import bev_png
    from sim.viz.bev import DPI, PANEL_INCHES

    truth, sensor, tracks = run
    out = bev_png(tmp_path / "sub" / "bev.png", [0, 12, 24], truth, sensor, tracks, [WALL],
                  60.0, 120.0, title="synthetic")
    img = read_png(out)
    assert img.shape[:2] == (round((PANEL_INCHES + 0.9) * DPI), round(3 * PANEL_INCHES * DPI))
    assert img[..., :3].std() > 0.05                       # not a blank canvas
    one = read_png(bev_png(tmp_path / "one.png", [5], truth, sensor, tracks))
    assert one.shape[1] == round(PANEL_INCHES * DPI)


def test_occluder_and_ghost_colours_are_drawn(run, tmp_path):
    from sim.viz import bev_png
    from sim.viz.style import OCCLUDER_RGBA, ORIGIN_RGBA

    truth, sensor, tracks = run
    img = read_png(bev_png(tmp_path / "c.png", [12], truth, sensor, tracks, [WALL], 60.0, 360.0))
    rgb = img[..., :3]

    def near(colour, alpha):
        # a translucent fill over white: alpha * colour + (1 - alpha) * white
        target = alpha * np.asarray(colour[:3]) / 255.0 + (1 - alpha)
        return (np.abs(rgb - target).max(axis=-1) < 0.04).sum()

    assert near(OCCLUDER_RGBA, 0.55) > 50
    assert near(ORIGIN_RGBA[0], 0.45) > 20        # true detections
    assert near(ORIGIN_RGBA[1], 0.45) > 5         # the ghost


def test_bad_frames_rejected(run, tmp_path):
    from sim.viz import bev_png

    truth, sensor, tracks = run
    with pytest.raises(ValueError, match="out of range"):
        bev_png(tmp_path / "x.png", [99], truth, sensor, tracks)
    with pytest.raises(ValueError, match="no frames"):
        bev_png(tmp_path / "x.png", [], truth, sensor, tracks)
