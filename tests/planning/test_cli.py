"""``rtg plan`` end to end through the real command, and the result picture."""

from __future__ import annotations

import dataclasses
import json

import cv2
import numpy as np
import pytest

from rtg.cli import main
from rtg.planning import draw_plan, false_color_depth, plan


@pytest.fixture
def files(scene, tmp_path):
    np.save(tmp_path / "depth.npy", scene.depth)
    cv2.imwrite(str(tmp_path / "depth.png"), np.round(scene.depth * 1000).astype(np.uint16))
    cv2.imwrite(str(tmp_path / "color.png"), scene.rgb[..., ::-1])
    (tmp_path / "K.json").write_text(json.dumps(scene.K.tolist()))
    return tmp_path


def _run(capsys, argv):
    rc = main(["plan", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_writes_json_and_picture(scene, files, model_path, capsys) -> None:
    out_dir = files / "out"
    rc, out, err = _run(capsys, ["--depth", str(files / "depth.png"), "--color", str(files / "color.png"),
                                 "--intrinsics", str(files / "K.json"), "--model", str(model_path), "--search", "cem",
                                 "--budget", "30", "--seed", "0", "--query", f"color={scene.colors[1]}",
                                 "--out", str(out_dir), "--json", str(files / "r.json")])
    assert rc == 0, err
    doc = json.loads((files / "r.json").read_text())
    assert json.loads(out) == doc == json.loads((out_dir / "plan.json").read_text())
    assert set(doc) == {"grasp", "pose_camera", "detection", "view", "timings"}
    assert doc["view"]["name"] == "camera" and abs(doc["view"]["camera_tilt_deg"] - 18.0) < 2.0
    assert set(doc["grasp"]) == {"u", "v", "z", "theta", "quality"}
    assert set(doc["pose_camera"]) == {"position", "quaternion"} and len(doc["pose_camera"]["quaternion"]) == 4
    assert set(doc["detection"]) == {"bbox", "area_px"} and len(doc["detection"]["bbox"]) == 4
    assert {"load", "discover", "search", "total"} <= set(doc["timings"])
    g = doc["grasp"]
    assert scene.seg[int(round(g["v"])), int(round(g["u"]))] == 1  # the queried object
    x0, y0, x1, y1 = doc["detection"]["bbox"]
    assert x0 <= g["u"] < x1 and y0 <= g["v"] < y1
    pic = cv2.imread(str(out_dir / "plan.png"))
    assert pic.shape == (480, 640, 3)
    assert "grasp at" in err


def test_cli_workspace_restricts_the_objects(scene, files, model_path, capsys) -> None:
    """``--workspace-px`` (a pixel polygon) keeps only the object whose centroid lies inside: ``--query largest``
    then plans on it even when the other object is larger; a polygon of two points is a one-line error."""
    areas = [int((scene.seg == i).sum()) for i in range(2)]
    small = int(np.argmin(areas))
    v, u = np.nonzero(scene.seg == small)
    x0, y0, x1, y1 = u.min() - 5, v.min() - 5, u.max() + 5, v.max() + 5
    poly = f"{x0},{y0};{x1},{y0};{x1},{y1};{x0},{y1}"
    base = ["--depth", str(files / "depth.png"), "--color", str(files / "color.png"), "--intrinsics",
            str(files / "K.json"), "--model", str(model_path), "--search", "cem", "--budget", "20"]
    rc, out, err = _run(capsys, [*base, "--workspace-px", poly])
    assert rc == 0, err
    g = json.loads(out)["grasp"]
    assert scene.seg[int(round(g["v"])), int(round(g["u"]))] == small
    rc, out, err = _run(capsys, [*base, "--workspace-px", "0,0;10,10"])
    assert rc == 1 and "workspace_px" in err and len(err.strip().splitlines()) == 1


def test_cli_no_grasp_exits_zero_with_reason(scene, files, model_path, capsys) -> None:
    np.save(files / "zero.npy", np.zeros_like(scene.depth))
    rc, out, err = _run(capsys, ["--depth", str(files / "zero.npy"), "--intrinsics", "525,525,320,239",
                                 "--model", str(model_path), "--out", str(files / "o")])
    assert rc == 0
    doc = json.loads(out)
    assert doc["grasp"] is None and doc["pose_camera"] is None and "no valid pixel" in doc["reason"]
    assert "no valid pixel" in err
    assert (files / "o" / "plan.png").is_file()


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--depth", "{d}/nothere.npy", "--intrinsics", "{d}/K.json"], "nothere.npy"),
        (["--depth", "{d}/color.png", "--intrinsics", "{d}/K.json"], "8-bit"),
        (["--depth", "{d}/depth.npy", "--intrinsics", "1050,1050,640,480"], "principal point"),
        (["--depth", "{d}/depth.npy", "--intrinsics", "{d}/K.json", "--query", "bogus"], "--query"),
        (["--depth", "{d}/depth.npy", "--intrinsics", "{d}/K.json", "--color", "{d}/small.png"], "small.png"),
        (["--depth", "{d}/depth.npy", "--intrinsics", "{d}/K.json", "--model", "{d}/none.pt"], "none.pt"),
    ],
)
def test_cli_bad_input_is_one_line_error(files, model_path, capsys, argv, match) -> None:
    cv2.imwrite(str(files / "small.png"), np.zeros((10, 10, 3), np.uint8))
    argv = [a.format(d=files) for a in argv]
    if "--model" not in argv:
        argv += ["--model", str(model_path)]
    rc, out, err = _run(capsys, argv)
    assert rc == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rtg plan: error:") and match in lines[0]
    assert "Traceback" not in err and out == ""


def test_picture_draws_mask_jaw_and_centre(scene, model) -> None:
    res = plan(scene.depth, scene.K, scene.rgb, model=model, search="cem", budget=30, rng=0)
    img = draw_plan(res, scene.depth, scene.rgb)
    assert img.shape == scene.rgb.shape and img.dtype == np.uint8
    g = res.grasp
    d = np.array([np.cos(g.theta), np.sin(g.theta)])
    half = res.jaw_width_px / 2
    # red jaw line pixels near both ends and between them, at the jaw width apart
    for t in (-0.8 * half, -0.4 * half, 0.4 * half, 0.8 * half):
        u, v = np.rint(np.array([g.u, g.v]) + t * d).astype(int)
        r, gg, b = img[v, u].astype(int)
        assert r > 180 and gg < 90 and b < 90, (t, img[v, u])
    # beyond the jaw ends (plus the finger bars) the line stops
    u, v = np.rint(np.array([g.u, g.v]) + (half + 0.2 * res.jaw_width_px + 4) * d).astype(int)
    assert not (img[v, u, 0] > 180 and img[v, u, 1] < 90)
    # target pixels away from the drawing are tinted green; the far background is untouched
    m = res.detection.mask
    inner = cv2.erode(m.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    plain = draw_plan(dataclasses.replace(res, grasp=None, jaw_width_px=None), scene.depth, scene.rgb)
    tinted = plain[inner].astype(int) - scene.rgb[inner].astype(int)
    assert inner.sum() > 100 and np.median(tinted[:, 1]) > 20
    bg = np.zeros_like(m)
    bg[400:, :] = True
    bare = draw_plan(dataclasses.replace(res, table=None), scene.depth, scene.rgb)
    np.testing.assert_array_equal(bare[bg], scene.rgb[bg])
    # the table's extent is drawn where its hull runs, and nowhere else in that band
    hull_px = (img[bg] != scene.rgb[bg]).any(axis=1)
    assert res.table is not None and 0 < hull_px.mean() < 0.1
    # without colour: a false-colour depth background, missing depth black
    depth = scene.depth.copy()
    depth[450:, :] = np.nan
    fc = false_color_depth(depth)
    assert (fc[450:] == 0).all() and fc[:400].std() > 0
    assert draw_plan(res, depth, None).shape == (480, 640, 3)
