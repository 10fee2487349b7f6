"""A test double of the GQ-CNN for the execution test while no trained checkpoint is shipped."""

from __future__ import annotations

import numpy as np


class GeometricQuality:
    """Scores a 32×32 grasp crop (96 px at fx = 525, jaw axis along the middle row) by geometry alone: both
    jaw ends (outer 3 columns of the middle rows) at least 1 cm deeper than the centre, the object flat
    (within 6 mm) across the jaw-normal through the centre, and the gripper depth z between 1 cm below the
    centre surface and 3 mm above the depth at the jaw ends. Same interface as
    :class:`rtg.grasp_net.QualityModel` for :func:`rtg.planning.plan` (``image_size``, ``predict_crops``)."""

    image_size = 32

    def predict_crops(self, images: np.ndarray, z: np.ndarray) -> np.ndarray:
        c = np.asarray(images, np.float64)[..., 0]
        z = np.asarray(z, np.float64)
        centre = c[:, 14:18, 14:18].mean((1, 2))
        ends = np.minimum(c[:, 14:18, 0:3].mean((1, 2)), c[:, 14:18, 29:32].mean((1, 2)))
        flat = np.abs(c[:, 8:24, 15:17] - centre[:, None, None]).max((1, 2))

        def s(x: np.ndarray) -> np.ndarray:
            return 1.0 / (1.0 + np.exp(-x))

        return (s((ends - centre - 0.01) / 0.002) * s((0.006 - flat) / 0.002) * s((z - centre - 0.01) / 0.002)
                * s((ends - z - 0.003) / 0.002))
