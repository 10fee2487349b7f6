"""Named object colours and a shading-robust colour classifier.

Every object in a scene is painted with one colour of :data:`PALETTE`; its name is what
``Query(color=...)`` matches later. The palette holds eight saturated colours spread around the hue circle
(no grey, white, black or brown: the table is light grey (0.75, 0.75, 0.75) and the floor a darker grey).

Lambertian shading multiplies an object's colour by a factor in (0, 1]; that changes brightness but not hue
or saturation, so :func:`color_name` classifies by hue in HSV. Specular highlights add white, which lowers
saturation but leaves the hue nearly unchanged. For a set of pixels :func:`dominant_color_name` takes the
saturation-weighted circular mean of their hues, so grey pixels (table, shadows) barely count.
"""

from __future__ import annotations

import numpy as np

from rtg.errors import InputError

__all__ = ["COLOR_NAMES", "PALETTE", "PALETTE_HUES", "color_name", "dominant_color_name", "rgb_to_hsv"]

PALETTE: dict[str, tuple[float, float, float]] = {
    "red": (0.90, 0.10, 0.10),
    "orange": (0.95, 0.47, 0.05),
    "yellow": (0.92, 0.88, 0.08),
    "green": (0.10, 0.72, 0.15),
    "cyan": (0.08, 0.75, 0.88),
    "blue": (0.10, 0.25, 0.92),
    "purple": (0.55, 0.15, 0.85),
    "pink": (0.95, 0.15, 0.60),
}
"""Colour name -> rgb in [0, 1] used to paint objects (alpha 1)."""

COLOR_NAMES: tuple[str, ...] = tuple(PALETTE)
"""The palette's names, in a fixed order (index ``i`` is the ``i``-th colour a scene hands out)."""


def _as_float_rgb(rgb: object, name: str, *, batch: bool) -> np.ndarray:
    """Validate ``rgb`` and return it as float64 in [0, 1]; (3,) or, if ``batch``, (N, 3)."""
    arr = np.asarray(rgb)
    ok_shape = arr.ndim == 2 and arr.shape[1] == 3 if batch else arr.shape == (3,)
    if not ok_shape:
        expected = "(N, 3)" if batch else "(3,)"
        raise InputError(f"{name}: expected an rgb array of shape {expected}, found shape {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise InputError(f"{name}: expected a numeric rgb array, found dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.integer):
        out = arr.astype(np.float64) / 255.0
    else:
        out = arr.astype(np.float64)
        if out.size and not np.all(np.isfinite(out)):
            raise InputError(f"{name}: expected finite rgb values, found NaN or inf")
        if out.size and out.max() > 1.0 + 1e-6:
            # floats on the 0-255 scale (e.g. a mean over uint8 pixels)
            out = out / 255.0
    if out.size and (out.min() < -1e-6 or out.max() > 1.0 + 1e-6):
        raise InputError(f"{name}: expected rgb in [0, 1] or 0-255, found range [{out.min()}, {out.max()}]")
    return np.clip(out, 0.0, 1.0)


def rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    """Convert rgb to hsv.

    Args:
        rgb: (..., 3) float in [0, 1].

    Returns:
        (..., 3) float64: hue in radians [0, 2π), saturation in [0, 1], value in [0, 1].
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx = rgb.max(axis=-1)
    mn = rgb.min(axis=-1)
    c = mx - mn
    safe_c = np.where(c > 0, c, 1.0)
    h = np.zeros_like(mx)
    h = np.where(mx == r, ((g - b) / safe_c) % 6.0, h)
    h = np.where((mx == g) & (mx != r), (b - r) / safe_c + 2.0, h)
    h = np.where((mx == b) & (mx != r) & (mx != g), (r - g) / safe_c + 4.0, h)
    h = np.where(c > 0, h, 0.0) * (np.pi / 3.0)
    s = np.where(mx > 0, c / np.where(mx > 0, mx, 1.0), 0.0)
    return np.stack([h % (2 * np.pi), s, mx], axis=-1)


PALETTE_HUES: dict[str, float] = {
    name: float(rgb_to_hsv(np.array(rgb))[0]) for name, rgb in PALETTE.items()
}
"""Colour name -> hue of its palette rgb, radians in [0, 2π)."""

_HUES = np.array([PALETTE_HUES[n] for n in COLOR_NAMES])


def _nearest_hue(h: float) -> str:
    d = np.abs(np.angle(np.exp(1j * (_HUES - h))))
    return COLOR_NAMES[int(np.argmin(d))]


def color_name(rgb: object) -> str:
    """Nearest palette colour name by hue, robust to shading.

    Args:
        rgb: (3,) colour: integers 0-255 (e.g. a uint8 pixel) or floats in [0, 1] (floats above 1 are read
            as 0-255, e.g. a mean over uint8 pixels).

    Returns:
        A name in :data:`COLOR_NAMES`: the palette colour whose hue is circularly nearest. An achromatic
        input (saturation 0) has no hue and maps to the colour nearest hue 0 (``"red"``).

    Raises:
        InputError: ``rgb`` is not shape (3,), not numeric, or out of range.
    """
    hsv = rgb_to_hsv(_as_float_rgb(rgb, "rgb", batch=False))
    return _nearest_hue(float(hsv[0]))


def dominant_color_name(pixels: object) -> str:
    """Palette colour of a set of pixels: nearest to their saturation-weighted circular mean hue.

    Each pixel contributes the unit hue vector (cos h, sin h) weighted by its saturation times its value,
    so grey (table), dark (shadow) and white (highlight) pixels barely count.

    Args:
        pixels: (N, 3) rgb, integers 0-255 or floats in [0, 1], N ≥ 1.

    Returns:
        A name in :data:`COLOR_NAMES`.

    Raises:
        InputError: ``pixels`` is not (N, 3) with N ≥ 1, or out of range.
    """
    px = _as_float_rgb(pixels, "pixels", batch=True)
    if px.shape[0] == 0:
        raise InputError("pixels: expected at least one pixel, found an empty (0, 3) array")
    hsv = rgb_to_hsv(px)
    w = hsv[:, 1] * hsv[:, 2]
    z = np.sum(w * np.exp(1j * hsv[:, 0]))
    if abs(z) == 0.0:
        return _nearest_hue(0.0)
    return _nearest_hue(float(np.angle(z) % (2 * np.pi)))
