"""Loading depth, colour and intrinsics files in every supported format, and the errors on bad files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from rtg.errors import InputError
from rtg.planning.io import check_intrinsics_for_image, load_color, load_depth, load_intrinsics
from rtg.testing.intrinsics_files import write_intrinsics_files


def test_npy_depth_roundtrip_and_holes(scene, tmp_path) -> None:
    d = scene.depth.copy()
    d[10:20, 10:20] = 0.0
    d[30, 40] = np.nan
    d[31, 41] = -1.0
    np.save(tmp_path / "d.npy", d)
    out = load_depth(tmp_path / "d.npy")
    assert out.dtype == np.float32 and out.shape == d.shape
    holes = np.zeros(d.shape, bool)
    holes[10:20, 10:20] = True
    holes[30, 40] = holes[31, 41] = True
    np.testing.assert_array_equal(np.isnan(out), holes)
    np.testing.assert_array_equal(out[~holes], d[~holes])


def test_png16_depth_in_millimetres_and_other_scales(scene, tmp_path) -> None:
    mm = np.round(scene.depth * 1000.0).astype(np.uint16)
    mm[0:5, 0:5] = 0
    assert cv2.imwrite(str(tmp_path / "d.png"), mm)
    out = load_depth(tmp_path / "d.png")
    assert out.dtype == np.float32
    assert np.isnan(out[0:5, 0:5]).all()
    ok = ~np.isnan(out)
    assert ok.sum() == out.size - 25
    np.testing.assert_allclose(out[ok], scene.depth[ok], atol=0.5e-3 + 1e-6)
    # 0.1 mm units (e.g. some structured-light sensors) with --depth-scale 0.0001
    tenth = np.round(scene.depth * 10000.0).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "d01.png"), tenth)
    np.testing.assert_allclose(load_depth(tmp_path / "d01.png", depth_scale=1e-4), scene.depth, atol=0.05e-3 + 1e-6)
    # an integer .npy is taken as sensor units too
    np.save(tmp_path / "mm.npy", mm.astype(np.int32))
    np.testing.assert_allclose(load_depth(tmp_path / "mm.npy")[ok], scene.depth[ok], atol=0.5e-3 + 1e-6)


def test_bad_depth_files_name_the_file(scene, tmp_path) -> None:
    garbage = tmp_path / "broken.png"
    garbage.write_bytes(b"this is not an image")
    with pytest.raises(InputError, match="broken.png"):
        load_depth(garbage)
    with pytest.raises(InputError, match="no such file"):
        load_depth(tmp_path / "missing.npy")
    (tmp_path / "bad.npy").write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(InputError, match="bad.npy"):
        load_depth(tmp_path / "bad.npy")
    cv2.imwrite(str(tmp_path / "eight.png"), np.zeros((20, 20), np.uint8))
    with pytest.raises(InputError, match="8-bit"):
        load_depth(tmp_path / "eight.png")
    np.save(tmp_path / "rgb.npy", scene.rgb.astype(np.float32))
    with pytest.raises(InputError, match=r"one channel.*\(480, 640, 3\)"):
        load_depth(tmp_path / "rgb.npy")
    with pytest.raises(InputError, match="depth_scale"):
        load_depth(tmp_path / "rgb.npy", depth_scale=0.0)


def test_color_png_is_rgb_and_jpg_close(scene, tmp_path) -> None:
    cv2.imwrite(str(tmp_path / "c.png"), scene.rgb[..., ::-1])
    np.testing.assert_array_equal(load_color(tmp_path / "c.png", scene.depth.shape), scene.rgb)
    cv2.imwrite(str(tmp_path / "c.jpg"), scene.rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])
    jpg = load_color(tmp_path / "c.jpg")
    # channel order: a BGR mix-up would put the red channel's mean into blue
    assert np.abs(jpg.astype(float).mean((0, 1)) - scene.rgb.astype(float).mean((0, 1))).max() < 2.0
    with pytest.raises(InputError, match=r"c.png.*320x240.*640x480"):
        load_color(tmp_path / "c.png", (240, 320))
    (tmp_path / "x.jpg").write_text("not a jpeg")
    with pytest.raises(InputError, match="x.jpg"):
        load_color(tmp_path / "x.jpg")


def test_every_intrinsics_format_gives_K(scene, tmp_path) -> None:
    H, W = scene.depth.shape
    for kind, spec in write_intrinsics_files(scene.K, W, H, tmp_path).items():
        intr = load_intrinsics(spec)
        np.testing.assert_allclose(intr.K, scene.K, rtol=0, atol=1e-9, err_msg=kind)
        np.testing.assert_array_equal(check_intrinsics_for_image(intr, (H, W)), intr.K)
        if kind not in ("list", "plain", "offsets", "string"):
            assert (intr.width, intr.height) == (W, H), kind
        else:
            assert intr.width is None and intr.height is None, kind
    flat = tmp_path / "flat.json"
    flat.write_text(json.dumps({"K": scene.K.reshape(-1).tolist()}))
    np.testing.assert_allclose(load_intrinsics(flat).K, scene.K)


def test_open3d_matrix_is_column_major_and_the_real_camera_params_load(tmp_path) -> None:
    # Open3D stores intrinsic_matrix column-major: [fx, 0, 0, 0, fy, 0, cx, cy, 1]
    p = tmp_path / "o3d.json"
    p.write_text(json.dumps({"width": 640, "height": 480, "intrinsic_matrix": [600, 0, 0, 0, 601, 0, 320, 241, 1]}))
    np.testing.assert_array_equal(load_intrinsics(p).K, [[600, 0, 320], [0, 601, 241], [0, 0, 1]])
    real = Path(__file__).resolve().parents[3] / "shared" / "real" / "tabletop-realsense" / "camera_params.json"
    if not real.is_file():
        pytest.skip(f"the real frames are not here ({real}): ../shared is absent")
    d = json.loads(real.read_text())
    np.testing.assert_array_equal(load_intrinsics(real).K, [[d["fx"], 0, d["x_offset"]], [0, d["fy"], d["y_offset"]],
                                                          [0, 0, 1]])


@pytest.mark.parametrize("content, match", [
    ("image_width: 640\ncamera_matrix: {rows: 3, cols: 3}\n", "camera_matrix"),
    ("fx: 600\nfy: 600\ncx: 320\n", "principal point"),
    ("fx: [600]\nfy: 600\ncx: 320\ncy: 240\n", "fx"),
    ("K: [1, 2, 3]\n", "3x3"),
    (": : :\n  - [\n", "YAML"),
])
def test_bad_yaml_intrinsics_name_the_problem(tmp_path, content: str, match: str) -> None:
    p = tmp_path / "cam.yaml"
    p.write_text(content)
    with pytest.raises(InputError, match=match):
        load_intrinsics(p)


def test_intrinsics_that_do_not_fit_the_image(scene, tmp_path) -> None:
    H, W = scene.depth.shape
    # .intr of a 1280x960 calibration used on a 640x480 image
    big = np.array([[1050.0, 0, 640.0], [0, 1050.0, 480.0], [0, 0, 1]])
    specs = write_intrinsics_files(big, 2 * W, 2 * H, tmp_path)
    with pytest.raises(InputError, match=r"cam.intr.*1280x960.*640x480"):
        check_intrinsics_for_image(load_intrinsics(specs["intr"]), (H, W), "depth image d.png")
    # no size in the file: the principal point (640, 480) lies outside a 640x480 image
    with pytest.raises(InputError, match=r"K.json.*principal point \(cx=640, cy=480\).*640x480"):
        check_intrinsics_for_image(load_intrinsics(specs["list"]), (H, W))
    with pytest.raises(InputError, match="principal point"):
        check_intrinsics_for_image(load_intrinsics("525,525,700,240"), (H, W))


@pytest.mark.parametrize(
    "content, match",
    [
        ("{not json", "JSON"),
        (json.dumps([[1, 2], [3, 4]]), "3x3"),
        (json.dumps({"foo": 1}), "keys"),
        (json.dumps({"_fx": "a", "_fy": 1, "_cx": 1, "_cy": 1}), "autolab"),
        (json.dumps([[-5, 0, 1], [0, 5, 1], [0, 0, 1]]), "fx, fy > 0"),
    ],
)
def test_malformed_intrinsics_files(tmp_path, content, match) -> None:
    p = tmp_path / "k.json"
    p.write_text(content)
    with pytest.raises(InputError, match=match) as exc:
        load_intrinsics(p)
    assert "k.json" in str(exc.value)


def test_intrinsics_string_errors() -> None:
    with pytest.raises(InputError, match="fx,fy,cx,cy"):
        load_intrinsics("525,525,320")
    with pytest.raises(InputError, match="neither an existing file"):
        load_intrinsics("nowhere/K.json")
