"""Tests for rtg.colors: the palette is well separated and the classifier survives shading and noise."""

from __future__ import annotations

import colorsys
import itertools

import numpy as np
import pytest

from rtg.colors import COLOR_NAMES, PALETTE, PALETTE_HUES, color_name, dominant_color_name, rgb_to_hsv
from rtg.errors import InputError

TABLE_GREY = (0.75, 0.75, 0.75)


def test_palette_is_saturated_and_hue_separated() -> None:
    assert len(COLOR_NAMES) == 8
    assert set(COLOR_NAMES) == set(PALETTE)
    for name, rgb in PALETTE.items():
        h, s, v = colorsys.rgb_to_hsv(*rgb)
        assert s >= 0.8, name
        assert v >= 0.7, name
    hues = [colorsys.rgb_to_hsv(*PALETTE[n])[0] * 360.0 for n in COLOR_NAMES]
    for a, b in itertools.combinations(hues, 2):
        d = abs(a - b) % 360.0
        assert min(d, 360.0 - d) >= 25.0


def test_rgb_to_hsv_matches_colorsys() -> None:
    rng = np.random.default_rng(0)
    rgb = rng.random((200, 3))
    ours = rgb_to_hsv(rgb)
    ref = np.array([colorsys.rgb_to_hsv(*c) for c in rgb])
    np.testing.assert_allclose(ours[:, 0], ref[:, 0] * 2 * np.pi, atol=1e-9)
    np.testing.assert_allclose(ours[:, 1:], ref[:, 1:], atol=1e-12)
    for name, rgb_p in PALETTE.items():
        assert PALETTE_HUES[name] == pytest.approx(colorsys.rgb_to_hsv(*rgb_p)[0] * 2 * np.pi, abs=1e-9)


@pytest.mark.parametrize("name", COLOR_NAMES)
def test_shaded_noisy_palette_colours_map_back(name: str) -> None:
    rng = np.random.default_rng(COLOR_NAMES.index(name))
    base = np.array(PALETTE[name])
    for shade in np.linspace(0.4, 1.0, 13):
        for _ in range(20):
            c = np.clip(base * shade + rng.normal(0.0, 0.015, 3), 0.0, 1.0)
            assert color_name(c) == name, (shade, c)
            assert color_name(np.round(c * 255).astype(np.uint8)) == name, (shade, c)


@pytest.mark.parametrize("name", COLOR_NAMES)
def test_specular_highlight_keeps_name(name: str) -> None:
    # a white specular term mixed in (30 %) desaturates but keeps the hue
    c = 0.7 * np.array(PALETTE[name]) + 0.3
    assert color_name(c) == name


@pytest.mark.parametrize("name", COLOR_NAMES)
def test_dominant_colour_ignores_grey_pixels(name: str) -> None:
    rng = np.random.default_rng(1)
    n_obj, n_grey = 300, 600  # more table pixels than object pixels
    shade = rng.uniform(0.4, 1.0, (n_obj, 1))
    obj = np.clip(np.array(PALETTE[name]) * shade + rng.normal(0, 0.02, (n_obj, 3)), 0, 1)
    grey = np.clip(np.array(TABLE_GREY) * rng.uniform(0.3, 1.0, (n_grey, 1)) + rng.normal(0, 0.01, (n_grey, 3)), 0, 1)
    px = np.concatenate([obj, grey])
    assert dominant_color_name(px) == name
    assert dominant_color_name((px * 255).round().astype(np.uint8)) == name


def test_integer_and_float_scales_agree() -> None:
    for name, rgb in PALETTE.items():
        u8 = np.round(np.array(rgb) * 255).astype(np.uint8)
        assert color_name(u8) == color_name(u8.astype(np.float64)) == color_name(u8 / 255.0) == name


@pytest.mark.parametrize("bad", [np.zeros(4), np.zeros((2, 3)), np.zeros((1, 3)), [0.1, 0.2], "red"])
def test_bad_shape_raises(bad: object) -> None:
    with pytest.raises(InputError, match="rgb"):
        color_name(bad)


def test_bad_values_raise() -> None:
    with pytest.raises(InputError):
        color_name([np.nan, 0.1, 0.2])
    with pytest.raises(InputError):
        color_name([-0.5, 0.1, 0.2])
    with pytest.raises(InputError):
        dominant_color_name(np.zeros((0, 3)))
    with pytest.raises(InputError):
        dominant_color_name(np.zeros(3))
