"""Loading a user's depth image, colour image and camera intrinsics from files.

Supported inputs:

* depth: ``.npy`` (float, metres along the optical axis; an integer array is taken as sensor units times
  ``depth_scale``), or a 16-bit single-channel PNG / TIFF (sensor units, millimetres by default:
  ``depth_scale = 0.001`` metres per unit). Missing returns (0, NaN, ±inf, negative) become NaN; the
  planner treats NaN as "no depth" (discovery ignores the pixel, the GQ-CNN crop fills it from the nearest
  valid pixel).
* colour: any image OpenCV reads (PNG, JPG, ...); returned as RGB uint8 (OpenCV reads BGR).
* intrinsics, from a JSON or YAML file:

  - a 3×3 matrix (a list of lists, or ``{"K": [[...], ...]}``, flat lists of 9 numbers row-major allowed),
    optionally with ``width`` / ``height``;
  - a plain ``{"fx", "fy", "cx", "cy"}`` (the principal point also as ``x_offset`` / ``y_offset``, as some
    RealSense tools write it, or ``ppx`` / ``ppy``, as pyrealsense2's ``rs.intrinsics``);
  - Open3D's ``PinholeCameraIntrinsic`` JSON (``width``, ``height``, ``intrinsic_matrix``: 9 numbers,
    column-major);
  - a ROS ``camera_info`` YAML of ``camera_calibration`` (``image_width``, ``image_height``,
    ``camera_matrix: {rows, cols, data}``), or a dumped ``sensor_msgs/CameraInfo`` (``width``, ``height``, ``K``
    in ROS 1 or ``k`` in ROS 2, row-major);
  - the Dex-Net / autolab_core ``.intr`` JSON (``_fx``, ``_fy``, ``_cx``, ``_cy``, optional ``_skew``,
    ``_width``, ``_height``);

  or the string ``"fx,fy,cx,cy"``. Distortion coefficients are ignored (rectify the images first).

Every problem raises :class:`rtg.errors.InputError` naming the file and what was expected and found.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import cv2
import numpy as np

from rtg.camera import Intrinsics, check_intrinsics, check_intrinsics_for_image
from rtg.errors import InputError

__all__ = ["Intrinsics", "load_depth", "load_color", "load_intrinsics", "check_intrinsics_for_image"]

_NUMBERS = re.compile(r"^\s*[-+0-9.eE]+\s*(,\s*[-+0-9.eE]+\s*){3}$")


def _readable(path: str | os.PathLike[str], what: str) -> Path:
    p = Path(path)
    if not p.is_file():
        found = "a folder" if p.is_dir() else "no such file"
        raise InputError(f"{what} {p}: expected a readable file, found {found}")
    return p


def load_depth(path: str | os.PathLike[str], *, depth_scale: float = 0.001) -> np.ndarray:
    """Read a depth image in metres.

    Args:
        path: ``.npy`` (float metres, or integer sensor units) or a 16-bit PNG/TIFF (sensor units).
        depth_scale: metres per sensor unit of an integer image (0.001: millimetres).

    Returns:
        (H, W) float32 depth along the optical axis, metres; NaN where the sensor gave no depth
        (0, NaN, ±inf or negative in the file).

    Raises:
        InputError: missing or unreadable file, not a single-channel image, an 8-bit PNG (no depth
            resolution), a non-positive ``depth_scale``.
    """
    if not (isinstance(depth_scale, (int, float)) and np.isfinite(depth_scale) and depth_scale > 0):
        raise InputError(f"depth_scale: expected a positive number of metres per unit, found {depth_scale!r}")
    p = _readable(path, "depth image")
    if p.suffix.lower() == ".npy":
        try:
            arr = np.load(p, allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:
            raise InputError(f"depth image {p}: expected a NumPy .npy array, found an unreadable file ({exc})") from exc
        if not isinstance(arr, np.ndarray) or not (np.issubdtype(arr.dtype, np.floating)
                                                   or np.issubdtype(arr.dtype, np.integer)):
            raise InputError(f"depth image {p}: expected a float (metres) or integer array, found dtype {arr.dtype}")
        scale = 1.0 if np.issubdtype(arr.dtype, np.floating) else float(depth_scale)
    else:
        arr = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
        if arr is None:
            raise InputError(f"depth image {p}: expected a .npy array or a 16-bit PNG/TIFF, found a file OpenCV "
                             "cannot read")
        if arr.dtype == np.uint8:
            raise InputError(f"depth image {p}: expected a 16-bit depth image (e.g. millimetres), found an 8-bit "
                             "image (no depth resolution; is this the colour image?)")
        scale = 1.0 if np.issubdtype(arr.dtype, np.floating) else float(depth_scale)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[..., 0]
    if arr.ndim != 2:
        raise InputError(f"depth image {p}: expected one channel of shape (H, W), found shape {arr.shape}")
    if arr.shape[0] < 8 or arr.shape[1] < 8:
        raise InputError(f"depth image {p}: expected at least 8x8 pixels, found {arr.shape}")
    depth = arr.astype(np.float64) * scale
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(depth) & (depth > 0))
    depth[bad] = np.nan
    return depth.astype(np.float32)


def load_color(path: str | os.PathLike[str], shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read a colour image as RGB.

    Args:
        path: any image OpenCV reads (PNG, JPG, BMP, TIFF); grey images are expanded to 3 channels,
            an alpha channel is dropped, 16-bit images are scaled to 8 bits.
        shape: (H, W) the image must have (the depth image's), or None.

    Returns:
        (H, W, 3) uint8 RGB.

    Raises:
        InputError: missing/unreadable file, or a size other than ``shape``.
    """
    p = _readable(path, "colour image")
    bgr = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(f"colour image {p}: expected a PNG/JPG image, found a file OpenCV cannot read")
    if shape is not None and bgr.shape[:2] != tuple(shape):
        raise InputError(f"colour image {p}: expected the depth image's size {shape[1]}x{shape[0]} (WxH), found "
                         f"{bgr.shape[1]}x{bgr.shape[0]}; register the colour image to the depth image first")
    return np.ascontiguousarray(bgr[..., ::-1])


def _matrix(value: object, source: str) -> np.ndarray:
    try:
        K = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"intrinsics {source}: expected a 3x3 matrix of numbers, found {value!r}") from exc
    if K.shape == (9,):
        K = K.reshape(3, 3)
    if K.shape != (3, 3):
        raise InputError(f"intrinsics {source}: expected a 3x3 matrix (or 9 numbers), found shape {K.shape}")
    return K


def _number(obj: dict, key: str, source: str, fmt: str) -> float:
    try:
        v = float(obj[key])
    except (TypeError, ValueError) as exc:
        raise InputError(f"intrinsics {source}: expected a number for {key!r} ({fmt}), found {obj[key]!r}") from exc
    return v


def _size(obj: dict, source: str) -> tuple[int | None, int | None]:
    for wk, hk in (("width", "height"), ("image_width", "image_height"), ("_width", "_height")):
        if obj.get(wk) is not None and obj.get(hk) is not None:
            try:
                return int(obj[wk]), int(obj[hk])
            except (TypeError, ValueError) as exc:
                raise InputError(f"intrinsics {source}: expected integer {wk}/{hk}, found "
                                 f"{obj[wk]!r}/{obj[hk]!r}") from exc
    return None, None


def _ros_matrix(value: object, source: str) -> np.ndarray:
    """A ROS matrix: ``{rows, cols, data}`` (camera_info YAML of camera_calibration) or a flat list (a dumped
    ``sensor_msgs/CameraInfo``: ``K`` in ROS 1, ``k`` in ROS 2), row-major."""
    if isinstance(value, dict):
        if "data" not in value:
            raise InputError(f"intrinsics {source}: expected camera_matrix {{rows, cols, data}}, found keys "
                             f"{sorted(value)}")
        value = value["data"]
    return _matrix(value, source)


def _from_mapping(obj: object, source: str) -> Intrinsics:
    """Intrinsics from a parsed JSON / YAML document (see :func:`load_intrinsics` for the formats)."""
    if not isinstance(obj, dict):
        return Intrinsics(_matrix(obj, source), None, None, source)
    width, height = _size(obj, source)
    if "_fx" in obj:  # autolab_core CameraIntrinsics.save
        for key in ("_fx", "_cx", "_cy"):
            if key not in obj:
                raise InputError(f"intrinsics {source}: expected an autolab .intr JSON with _fx, _fy, _cx, _cy, "
                                 f"found no {key!r}")
        fx = _number(obj, "_fx", source, "autolab .intr")
        fy = _number(obj, "_fy", source, "autolab .intr") if "_fy" in obj else fx
        cx, cy = _number(obj, "_cx", source, "autolab .intr"), _number(obj, "_cy", source, "autolab .intr")
        skew = _number(obj, "_skew", source, "autolab .intr") if obj.get("_skew") is not None else 0.0
        K = np.array([[fx, skew, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    elif "fx" in obj:  # plain {"fx", "fy", "cx", "cy"} (principal point also as x_offset / y_offset, ppx / ppy)
        px = next((k for k in ("cx", "x_offset", "ppx") if k in obj), None)
        py = next((k for k in ("cy", "y_offset", "ppy") if k in obj), None)
        if px is None or py is None:
            raise InputError(f"intrinsics {source}: expected fx, fy and the principal point as cx/cy (or "
                             f"x_offset/y_offset, ppx/ppy), found keys {sorted(obj)}")
        fx, cx, cy = (_number(obj, k, source, "fx/fy/cx/cy") for k in ("fx", px, py))
        fy = _number(obj, "fy", source, "fx/fy/cx/cy") if "fy" in obj else fx
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    elif "intrinsic_matrix" in obj:  # Open3D PinholeCameraIntrinsic: 9 numbers, column-major (Eigen)
        M = _matrix(obj["intrinsic_matrix"], source)
        K = M.T if np.ndim(obj["intrinsic_matrix"]) == 1 else M  # a nested 3x3 list is read as written
    elif "camera_matrix" in obj:  # ROS camera_calibration YAML (or an OpenCV-style JSON with a 3x3 list)
        K = _ros_matrix(obj["camera_matrix"], source)
    elif "K" in obj or "k" in obj:  # {"K": 3x3} or a dumped sensor_msgs/CameraInfo (K / k: 9 numbers, row-major)
        K = _ros_matrix(obj["K"] if "K" in obj else obj["k"], source)
    else:
        raise InputError(f"intrinsics {source}: expected a 3x3 list of lists, {{'K': ...}}, {{fx, fy, cx, cy}}, "
                         f"an Open3D intrinsic_matrix, a ROS camera_info (camera_matrix / K) or an autolab .intr "
                         f"(_fx, _fy, _cx, _cy), found keys {sorted(obj)}")
    return Intrinsics(K, width, height, source)


def _parse_file(p: Path) -> object:
    """A JSON or YAML document (YAML for ``.yaml`` / ``.yml``, and as the fallback when JSON fails)."""
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"intrinsics {p}: expected a JSON or YAML text file, found unreadable content "
                         f"({exc})") from exc
    if p.suffix.lower() not in (".yaml", ".yml"):
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            json_error = exc
    else:
        json_error = None
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        what = "JSON" if json_error is not None else "YAML"
        raise InputError(f"intrinsics {p}: expected a {what} file, found unreadable content "
                         f"({json_error if json_error is not None else exc})") from exc


def load_intrinsics(spec: str | os.PathLike[str] | np.ndarray) -> Intrinsics:
    """Read camera intrinsics.

    Args:
        spec: a JSON or YAML file (formats in the module docstring), the string ``"fx,fy,cx,cy"`` (pixels), or a
            (3, 3) array.

    Returns:
        :class:`Intrinsics` (K validated: finite, fx, fy > 0, last row (0, 0, 1)).

    Raises:
        InputError: neither an existing file nor four numbers; unreadable JSON; a malformed matrix.
    """
    if isinstance(spec, np.ndarray):
        info = Intrinsics(_matrix(spec, "array"), None, None, "array")
    else:
        text = str(spec)
        p = Path(text)
        if p.is_file():
            info = _from_mapping(_parse_file(p), str(p))
        elif _NUMBERS.match(text):
            try:
                fx, fy, cx, cy = (float(x) for x in text.split(","))
            except ValueError as exc:
                raise InputError(f"intrinsics {text!r}: expected four numbers 'fx,fy,cx,cy', found {text!r}") from exc
            info = Intrinsics(np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]), None, None, repr(text))
        else:
            raise InputError(f"intrinsics {text!r}: expected a JSON / .intr file or 'fx,fy,cx,cy', found neither "
                             "an existing file nor four comma-separated numbers")
    check_intrinsics(info.K, f"intrinsics {info.source}")
    return info
