"""Episode videos: a side camera recorded while the robot moves, plus the annotated first frame.

:class:`VideoRecorder` is a world step hook (``world.add_step_hook(recorder)``): every ``every`` physics
steps it renders the scene from a camera beside the table that shows both the reach and the lift.
:func:`draw_detection_and_grasp` draws the detection mask and the planned grasp (jaw line, centre) on the
camera image for the first frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rtg.errors import ConfigError

__all__ = ["VideoRecorder", "draw_detection_and_grasp", "write_video"]


def draw_detection_and_grasp(
    rgb: np.ndarray, mask: np.ndarray | None, grasp: np.ndarray | None, K: np.ndarray, width_m: float = 0.08
) -> np.ndarray:
    """The RGB image with the mask outlined (white) and the grasp drawn (red jaw line, yellow centre).

    Args:
        rgb: (H, W, 3) uint8.
        mask: (H, W) bool or None.
        grasp: (4,) [u px, v px, z m, θ rad] or None.
        K: (3, 3) intrinsics (the jaw line is ``width_m`` long at depth z).
        width_m: jaw opening, metres.

    Returns:
        (H, W, 3) uint8 RGB.
    """
    import cv2

    img = np.ascontiguousarray(rgb.copy())
    if mask is not None and mask.any():
        # outline only: a tint would change the object's colour, which is what a colour query asked for
        contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(img, contours, -1, (255, 255, 255), 2)
    if grasp is not None:
        u, v, z, th = (float(x) for x in grasp)
        half = 0.5 * width_m * K[0, 0] / z
        d = np.array([np.cos(th), np.sin(th)]) * half
        a = (int(round(u - d[0])), int(round(v - d[1])))
        b = (int(round(u + d[0])), int(round(v + d[1])))
        cv2.line(img, a, b, (255, 0, 0), 2)
        n = np.array([-np.sin(th), np.cos(th)]) * 6
        for p in (a, b):
            cv2.line(img, (int(p[0] - n[0]), int(p[1] - n[1])), (int(p[0] + n[0]), int(p[1] + n[1])), (255, 0, 0), 2)
        cv2.circle(img, (int(round(u)), int(round(v))), 3, (255, 255, 0), -1)
    return img


def write_video(frames: list[np.ndarray], path: Path, fps: float = 30.0) -> Path:
    """Write RGB frames (all the same (H, W, 3) uint8) as MP4 (mp4v); falls back to GIF when no MP4
    encoder is available. Returns the path written (suffix may change to ``.gif``)."""
    import cv2

    if not frames:
        raise ConfigError("write_video: no frames")
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    if path.suffix.lower() == ".mp4":
        out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
        if out.isOpened():
            try:
                for f in frames:
                    out.write(np.ascontiguousarray(f[..., ::-1]))
            finally:
                out.release()
            return path
        path = path.with_suffix(".gif")
    from PIL import Image

    imgs = [Image.fromarray(f) for f in frames]
    imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
    return path


class VideoRecorder:
    """Renders a side view every ``every`` physics steps (a world step hook).

    Args:
        width, height: frame size, pixels.
        every: physics steps between frames (8 at 240 Hz = 30 frames per simulated second).
        camera: optional ``rtg.sim.config.CameraConfig``; default a camera beside the table, 1.3 m away.
    """

    def __init__(self, width: int = 320, height: int = 240, every: int = 8, camera=None) -> None:
        from rtg.sim.camera import Camera
        from rtg.sim.config import CameraConfig

        if every < 1:
            raise ConfigError(f"VideoRecorder.every: expected >= 1, found {every}")
        cfg = camera or CameraConfig(
            width=width, height=height, fy=0.9 * height, distance=1.3, tilt_deg=55.0, azimuth_deg=-70.0,
            target=(0.40, 0.0, 0.55),
        )
        self.camera = Camera(cfg)
        self.every = every
        self.frames: list[np.ndarray] = []
        self.title: np.ndarray | None = None

    def __call__(self, world) -> None:
        if world.steps % self.every == 0:
            self.frames.append(self.camera.render(world.client).rgb)

    def add_title(self, image: np.ndarray, seconds: float = 1.5, fps: float = 30.0) -> None:
        """Show ``image`` (any size; resized to the frame size) for ``seconds`` at the start of the video."""
        import cv2

        h, w = self.camera.config.height, self.camera.config.width
        self.title = cv2.resize(image, (w, h), interpolation=cv2.INTER_AREA)
        self._title_frames = int(seconds * fps)

    def save(self, path: Path, fps: float = 30.0) -> Path:
        """Write the title (if any) and the recorded frames."""
        frames = ([self.title] * getattr(self, "_title_frames", 0) if self.title is not None else []) + self.frames
        return write_video(frames, path, fps)
