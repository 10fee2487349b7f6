"""Episode videos: the recorder renders every k steps, frames are written and read back, drawing is visible."""

from __future__ import annotations

import numpy as np

from rtg.eval.video import VideoRecorder, draw_detection_and_grasp, write_video
from rtg.sim import SimConfig, World


def test_recorder_renders_every_k_steps_and_writes_a_readable_mp4(tmp_path):
    import cv2

    rec = VideoRecorder(width=64, height=48, every=4)
    with World(SimConfig(num_objects=0)) as w:
        w.reset(seed=0)
        w.add_step_hook(rec)
        w.step(20)
    assert len(rec.frames) == 5 and rec.frames[0].shape == (48, 64, 3)
    rec.add_title(np.zeros((480, 640, 3), np.uint8), seconds=0.1, fps=30)
    path = rec.save(tmp_path / "ep.mp4")
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == 5 + 3


def test_gif_fallback(tmp_path):
    frames = [np.full((8, 8, 3), i * 40, np.uint8) for i in range(3)]
    p = write_video(frames, tmp_path / "x.gif")
    assert p.suffix == ".gif" and p.stat().st_size > 0


def test_drawing_marks_the_mask_outline_and_the_jaw_line():
    rgb = np.zeros((100, 100, 3), np.uint8)
    mask = np.zeros((100, 100), bool)
    mask[40:60, 40:60] = True
    K = np.array([[525.0, 0, 50], [0, 525, 50], [0, 0, 1]])
    out = draw_detection_and_grasp(rgb, mask, np.array([50.0, 50.0, 0.7, 0.0]), K)
    assert (out[40, 45] == 255).all()  # outline
    assert out[50, 50, 0] > 200 or out[50, 30, 0] == 255  # centre / jaw line drawn
    assert out[50, 25, 0] == 255 and out[50, 25, 1] == 0  # the jaw line spans 0.08 m · 525 / 0.7 = 60 px
    assert out[10, 10].sum() == 0  # elsewhere untouched
