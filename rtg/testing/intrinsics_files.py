"""Camera-intrinsics files in every format :func:`rtg.planning.load_intrinsics` reads, for the planning tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["write_intrinsics_files"]


def write_intrinsics_files(K: np.ndarray, W: int, H: int, folder: Path) -> dict[str, str]:
    """Write ``K`` in every intrinsics format rtg reads, each as the tool that makes it writes it.

    Args:
        K: (3, 3) intrinsics, pixels.
        W, H: image width and height written into the files that hold one, pixels.
        folder: existing folder the files are written to.

    Returns:
        The intrinsics argument of each format by name: ``list`` (a 3 x 3 JSON list), ``dict`` (``{"K", "width",
        "height"}``), ``intr`` (autolab ``.intr``), ``plain`` (``{"fx", "fy", "cx", "cy"}``), ``offsets``
        (``{"fx", "fy", "x_offset", "y_offset"}``), ``open3d`` (``PinholeCameraIntrinsic`` JSON, column-major),
        ``ros_calibration`` (a ``camera_calibration`` camera_info YAML), ``ros1_msg`` / ``ros2_msg`` (a dumped
        ``sensor_msgs/CameraInfo``, ``K`` / ``k``) (paths), and ``string`` (``"fx,fy,cx,cy"``). Every format
        but ``list``, ``plain``, ``offsets`` and ``string`` carries the image size.
    """
    fx, fy, cx, cy = (float(x) for x in (K[0, 0], K[1, 1], K[0, 2], K[1, 2]))
    row = ", ".join(repr(float(x)) for x in K.reshape(-1))
    files = {
        "list": ("K.json", json.dumps(K.tolist())),
        "dict": ("Kd.json", json.dumps({"K": K.tolist(), "width": W, "height": H})),
        "intr": ("cam.intr", json.dumps({"_frame": "camera", "_fx": fx, "_fy": fy, "_cx": cx, "_cy": cy,
                                         "_skew": 0.0, "_height": H, "_width": W, "_K": 0})),
        "plain": ("plain.json", json.dumps({"fx": fx, "fy": fy, "cx": cx, "cy": cy})),
        "offsets": ("camera_params.json", json.dumps({"fx": fx, "fy": fy, "x_offset": cx, "y_offset": cy})),
        "open3d": ("open3d.json", json.dumps({"width": W, "height": H,
                                              "intrinsic_matrix": K.T.reshape(-1).tolist()})),
        "ros_calibration": ("camera_info.yaml", (
            f"image_width: {W}\nimage_height: {H}\ncamera_name: camera\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
            f"  data: [{row}]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
            f"  data: [0, 0, 0, 0, 0]\nrectification_matrix:\n  rows: 3\n  cols: 3\n"
            f"  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n"
            f"  data: [{fx}, 0, {cx}, 0, 0, {fy}, {cy}, 0, 0, 0, 1, 0]\n")),
        "ros1_msg": ("camera_info_ros1.yaml", (
            f"header:\n  seq: 1\n  frame_id: camera_color_optical_frame\nheight: {H}\nwidth: {W}\n"
            f"distortion_model: plumb_bob\nD: [0.0, 0.0, 0.0, 0.0, 0.0]\nK: [{row}]\n"
            f"R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\nP: [{fx}, 0.0, {cx}, 0.0, 0.0, {fy}, {cy}, 0.0, 0.0, "
            f"0.0, 1.0, 0.0]\nbinning_x: 0\nbinning_y: 0\n")),
        "ros2_msg": ("camera_info_ros2.yaml", (
            f"header:\n  frame_id: camera_color_optical_frame\nheight: {H}\nwidth: {W}\n"
            f"distortion_model: plumb_bob\nd:\n- 0.0\n- 0.0\n- 0.0\n- 0.0\n- 0.0\nk:\n"
            + "".join(f"- {float(x)!r}\n" for x in K.reshape(-1)) + "binning_x: 0\nbinning_y: 0\n")),
    }
    out = {}
    for kind, (name, text) in files.items():
        (folder / name).write_text(text)
        out[kind] = str(folder / name)
    out["string"] = f"{fx},{fy},{cx},{cy}"
    return out
