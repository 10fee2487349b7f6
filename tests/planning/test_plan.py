"""``rtg.planning.plan`` on World images: the grasp lies on the target, in every file format and at another
image size; explicit "no grasp" results; the camera-scaled crop against independent references."""

from __future__ import annotations

import json
import shutil

import cv2
import numpy as np
import pytest

from rtg.camera import backproject_pixels
from rtg.detect.query import Query
from rtg.errors import AssetError, ConfigError, InputError
from rtg.grasp.crop import extract_crops
from rtg.grasp.geometry import pose_to_image_grasp
from rtg.planning import PlannerConfig, crop_size_for, make_quality_fn, plan, plan_files
from rtg.testing.intrinsics_files import write_intrinsics_files


def _on_object(res, seg: np.ndarray) -> int:
    """The ground-truth object id under the grasp centre (-1: background)."""
    assert res.grasp is not None, res.reason
    u, v = int(round(res.grasp.u)), int(round(res.grasp.v))
    return int(seg[v, u])


def _target_id(res, seg: np.ndarray) -> int:
    """The ground-truth object the selected detection covers most (IoU >= 0.5 required)."""
    m = res.detection.mask
    ids, counts = np.unique(seg[m], return_counts=True)
    best = int(ids[np.argmax(counts)])
    gt = seg == best
    iou = (m & gt).sum() / (m | gt).sum()
    assert best >= 0 and iou >= 0.5, (best, iou)
    return best


def test_default_path_grasps_the_largest_object(scene, model_path) -> None:
    # the default search (ucb, budget 50) with a model loaded from a checkpoint file
    res = plan(scene.depth, scene.K, scene.rgb, model=model_path, rng=0)
    assert res.ok and res.reason is None
    areas = [(scene.seg == i).sum() for i in range(2)]
    assert _target_id(res, scene.seg) == int(np.argmax(areas))
    assert _on_object(res, scene.seg) == _target_id(res, scene.seg)
    assert res.detection.mask[int(round(res.grasp.v)), int(round(res.grasp.u))]
    assert 0.0 <= res.quality <= 1.0 and -np.pi / 2 <= res.grasp.theta < np.pi / 2
    assert res.crop_size == 96
    assert res.search.method == "ucb" and len(res.search.grasps) == 50
    # gripper depth: 0.5–5 cm below the surface at the centre pixel
    surface = scene.depth[int(round(res.grasp.v)), int(round(res.grasp.u))]
    assert 0.005 - 1e-6 <= res.grasp.z - surface <= 0.05 + 1e-6  # float32 depth
    assert set(res.timings) == {"validate", "model", "discover", "select", "search", "pose", "total"}
    assert res.timings["total"] == pytest.approx(sum(v for k, v in res.timings.items() if k != "total"))


def test_pose_is_the_back_projected_grasp(scene, model) -> None:
    res = plan(scene.depth, scene.K, scene.rgb, model=model, search="cem", budget=30, rng=1)
    g, pose = res.grasp, res.pose_camera
    assert pose.frame == "camera" and pose.width == pytest.approx(0.08)
    # independent: pinhole back-projection by hand, approach = optical axis, inverse mapping recovers g
    fx, fy, cx, cy = scene.K[0, 0], scene.K[1, 1], scene.K[0, 2], scene.K[1, 2]
    p = np.array([(g.u - cx) / fx * g.z, (g.v - cy) / fy * g.z, g.z])
    np.testing.assert_allclose(pose.position, p, atol=1e-9)
    np.testing.assert_allclose(pose.rotation[:, 2], [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(pose_to_image_grasp(pose, scene.K), g.to_array(), atol=1e-7)
    assert res.jaw_width_px == pytest.approx(0.08 * fx / g.z)
    # the TCP is within 5 cm of the target's visible surface points (it sits 0.5–5 cm below the surface)
    tid = _target_id(res, scene.seg)
    rows, cols = np.nonzero(scene.seg == tid)
    pts = backproject_pixels(np.column_stack([cols, rows]).astype(float), scene.depth[rows, cols], scene.K)
    assert np.min(np.linalg.norm(pts - pose.position, axis=1)) < 0.05


@pytest.mark.parametrize("depth_fmt", ["npy", "png16"])
@pytest.mark.parametrize("intr_fmt", ["list", "dict", "intr", "string"])
def test_files_in_every_format(scene, model_path, tmp_path, depth_fmt, intr_fmt) -> None:
    H, W = scene.depth.shape
    if depth_fmt == "npy":
        dpath = tmp_path / "depth.npy"
        np.save(dpath, scene.depth)
    else:
        dpath = tmp_path / "depth.png"
        cv2.imwrite(str(dpath), np.round(scene.depth * 1000).astype(np.uint16))
    cpath = tmp_path / "color.png"
    cv2.imwrite(str(cpath), scene.rgb[..., ::-1])
    spec = write_intrinsics_files(scene.K, W, H, tmp_path)[intr_fmt]
    res, images = plan_files(dpath, spec, cpath, model=model_path, search="random", budget=25, rng=0)
    assert res.ok, res.reason
    np.testing.assert_allclose(images.K, scene.K)
    assert _on_object(res, scene.seg) == _target_id(res, scene.seg)
    assert res.timings["load"] > 0 and res.timings["total"] >= res.timings["load"]


def test_colour_query_and_depth_only(scene, model) -> None:
    for obj in range(2):
        res = plan(scene.depth, scene.K, scene.rgb, query=Query(color=scene.colors[obj]), model=model,
                   search="cem", budget=30, rng=0)
        assert _target_id(res, scene.seg) == obj
        assert _on_object(res, scene.seg) == obj
    small = plan(scene.depth, scene.K, None, query=Query(smallest=True), model=model, search="cem", budget=30, rng=0)
    areas = [(scene.seg == i).sum() for i in range(2)]
    assert _on_object(small, scene.seg) == _target_id(small, scene.seg) == int(np.argmin(areas))
    assert small.detection.color is None


def test_same_seed_same_plan(scene, model) -> None:
    a = plan(scene.depth, scene.K, scene.rgb, model=model, search="ei", budget=12, rng=5)
    b = plan(scene.depth, scene.K, scene.rgb, model=model, search="ei", budget=12, rng=5)
    np.testing.assert_array_equal(a.grasp.to_array(), b.grasp.to_array())
    np.testing.assert_array_equal(a.pose_camera.quaternion, b.pose_camera.quaternion)
    assert a.quality == b.quality


def test_search_problem_is_what_plan_searches(scene, model) -> None:
    """Planner.search_problem + plan_grasp (the pipeline-search benchmark's path) repeat Planner.plan's search."""
    from rtg.bo_search import grasp_objective, plan_grasp
    from rtg.planning import Planner

    planner = Planner(PlannerConfig(search="ucb", budget=8), model=model)
    res = planner.plan(scene.depth, scene.K, scene.rgb, rng=5)
    sp = planner.search_problem(scene.depth, scene.K, scene.rgb, rng=5)
    assert sp.ok and sp.view == res.view and sp.mask.sum() == res.detection.mask.sum()
    gp = plan_grasp(sp.depth, sp.mask, sp.quality_fn(), method="ucb", budget=8, rng=sp.rng,
                    config=planner.config.grasp_search)
    np.testing.assert_array_equal(gp.result.X, res.search.result.X)
    np.testing.assert_array_equal(gp.result.y, res.search.result.y)
    obj = grasp_objective(sp.depth, sp.mask, sp.quality_fn(), planner.config.grasp_search)
    np.testing.assert_array_equal(obj.bounds, res.search.bounds)
    # one batch of all 8 instead of the search's batches: the network's float sums differ at ~1e-9
    np.testing.assert_allclose(obj(gp.result.X), gp.result.y, rtol=1e-5, atol=1e-9)


def test_missing_pixels_are_handled(scene, model) -> None:
    depth = scene.depth.copy()
    rng = np.random.default_rng(0)
    holes = rng.random(depth.shape) < 0.05
    depth[holes] = 0.0
    depth[:, :20] = np.nan
    res = plan(depth, scene.K, scene.rgb, model=model, search="cem", budget=30, rng=0)
    assert _on_object(res, scene.seg) == _target_id(res, scene.seg)
    v, u = int(round(res.grasp.v)), int(round(res.grasp.u))
    assert np.isfinite(depth[v, u]) and depth[v, u] > 0  # the search never centres a grasp on a hole


def _downsample(scene, f: int):
    """f-times smaller image: NaN-aware area average of depth, area-averaged rgb, nearest seg; K scaled about
    pixel centres (c' = (c + 0.5) / f − 0.5)."""
    H, W = scene.depth.shape
    valid = np.isfinite(scene.depth) & (scene.depth > 0)
    num = cv2.resize(np.where(valid, scene.depth, 0).astype(np.float64), (W // f, H // f), interpolation=cv2.INTER_AREA)
    den = cv2.resize(valid.astype(np.float64), (W // f, H // f), interpolation=cv2.INTER_AREA)
    depth = np.where(den > 0.99, num / np.maximum(den, 1e-9), np.nan).astype(np.float32)
    rgb = cv2.resize(scene.rgb, (W // f, H // f), interpolation=cv2.INTER_AREA)
    seg = scene.seg[f // 2 :: f, f // 2 :: f][: H // f, : W // f]
    K = scene.K.copy()
    K[0, 0] /= f
    K[1, 1] /= f
    K[0, 2] = (K[0, 2] + 0.5) / f - 0.5
    K[1, 2] = (K[1, 2] + 0.5) / f - 0.5
    return depth, rgb, seg, K


def test_half_size_image_grasps_the_same_object(scene, model) -> None:
    full = plan(scene.depth, scene.K, scene.rgb, model=model, search="cem", budget=30, rng=0)
    depth, rgb, seg, K = _downsample(scene, 2)
    assert depth.shape == (240, 320) and K[0, 0] == pytest.approx(262.5)
    for color in (rgb, None):
        half = plan(depth, K, color, model=model, search="cem", budget=30, rng=0)
        assert half.crop_size == 48
        assert _on_object(half, seg) == _target_id(half, seg) == _target_id(full, scene.seg)
        # the jaw opening in metres is the same: width_px * z / fx = 0.08 m at either resolution
        assert half.jaw_width_px * half.grasp.z / K[0, 0] == pytest.approx(0.08)


def test_scaled_crop_matches_the_full_resolution_crop(scene, model) -> None:
    """A 48-px crop of the half-size image sees the same metric window as the 96-px crop of the full image."""
    depth, _, _, K = _downsample(scene, 2)
    rng = np.random.default_rng(0)
    rows, cols = np.nonzero(scene.seg >= 0)
    pick = rng.choice(len(rows), 20, replace=False)
    u, v = cols[pick].astype(float) + 0.5, rows[pick].astype(float) + 0.5  # pixel corners: exact in both grids
    theta = rng.uniform(-np.pi / 2, np.pi / 2, 20)
    G_full = np.column_stack([u - 0.5, v - 0.5, np.full(20, 0.72), theta])  # centre between 4 pixels
    G_half = np.column_stack([(u - 0.5 + 0.5) / 2 - 0.5, (v - 0.5 + 0.5) / 2 - 0.5, np.full(20, 0.72), theta])
    a = extract_crops(scene.depth, G_full, crop_size=96)
    b = extract_crops(depth, G_half, crop_size=crop_size_for(K))
    wrong = extract_crops(depth, G_half, crop_size=96)  # unscaled crop: twice the metric window
    err, err_wrong = np.median(np.abs(a - b)), np.median(np.abs(a - wrong))
    assert err < 1e-3 and err < 0.1 * err_wrong, (err, err_wrong)
    # at the training focal length the quality function is exactly QualityModel.predict
    f = make_quality_fn(model, scene.depth, crop_size_for(scene.K))
    np.testing.assert_array_equal(f(G_full), model.predict(scene.depth, G_full))


def test_quality_fn_scores_on_one_torch_thread_and_restores_the_setting(scene, model) -> None:
    import torch

    before = torch.get_num_threads()
    seen: list[int] = []

    class Spy:
        image_size = model.image_size

        def predict_crops(self, crops, z):
            seen.append(torch.get_num_threads())
            return model.predict_crops(crops, z)

    G = np.array([[320.0, 240.0, 0.72, 0.0], [300.0, 250.0, 0.72, 0.5]])
    q1 = make_quality_fn(Spy(), scene.depth, 96)(G)
    q0 = make_quality_fn(Spy(), scene.depth, 96, torch_threads=None)(G)
    assert seen == [1, before] and torch.get_num_threads() == before
    np.testing.assert_allclose(q1, q0, atol=1e-6)
    with pytest.raises(ConfigError, match="torch_threads"):
        make_quality_fn(model, scene.depth, 96, torch_threads=0)


def test_crop_size_for_other_cameras() -> None:
    def K(fx, fy=None):
        return np.array([[fx, 0, 320], [0, fy or fx, 240], [0, 0, 1.0]])

    assert crop_size_for(K(525)) == 96
    assert crop_size_for(K(262.5)) == 48
    assert crop_size_for(K(1050)) == 192
    assert crop_size_for(K(615.0)) == round(96 * 615 / 525)  # RealSense D435 at 640x480
    assert crop_size_for(K(600), train_fx=600.0) == 96
    with pytest.raises(InputError, match=r"fx=150.*expected fx >= 17\d"):
        crop_size_for(K(150))
    with pytest.raises(InputError, match="square pixels"):
        crop_size_for(K(525, 640))


def test_no_grasp_results_say_why(scene, empty_scene, model) -> None:
    zero = plan(np.zeros_like(scene.depth), scene.K, scene.rgb, model=model, search="cem", rng=0)
    assert zero.grasp is None and zero.pose_camera is None and "no valid pixel" in zero.reason
    nan = plan(np.full(scene.depth.shape, np.nan, np.float32), scene.K, None, model=model, rng=0)
    assert nan.grasp is None and "no valid pixel" in nan.reason
    empty = plan(empty_scene.depth, empty_scene.K, empty_scene.rgb, model=model, search="cem", rng=0)
    assert empty.grasp is None and empty.detections == [] and "no object was detected" in empty.reason
    absent = next(c for c in ("red", "green", "blue", "yellow", "orange", "purple") if c not in scene.colors)
    miss = plan(scene.depth, scene.K, scene.rgb, query=Query(color=absent), model=model, search="cem", rng=0)
    assert miss.grasp is None and len(miss.detections) == 2 and f"no {absent} object" in miss.reason
    assert all(c in miss.reason for c in scene.colors)  # lists the colours seen
    nocolor = plan(scene.depth, scene.K, None, query=Query(color=scene.colors[0]), model=model, search="cem", rng=0)
    assert nocolor.grasp is None and "no colour" in nocolor.reason
    doc = json.loads(json.dumps(miss.to_dict()))
    assert set(doc) == {"grasp", "pose_camera", "detection", "view", "timings", "reason"} and doc["grasp"] is None


def test_shipped_checkpoint_is_the_default(scene, model_path, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("RTG_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(AssetError, match="gqcnn-cpu.pt"):
        plan(scene.depth, scene.K, scene.rgb)
    (tmp_path / "data" / "models").mkdir(parents=True)
    shutil.copy(model_path, tmp_path / "data" / "models" / "gqcnn-cpu.pt")
    monkeypatch.setenv("RTG_DATA", str(tmp_path / "data"))
    a = plan(scene.depth, scene.K, scene.rgb, search="cem", budget=20, rng=0)
    b = plan(scene.depth, scene.K, scene.rgb, model=model_path, search="cem", budget=20, rng=0)
    np.testing.assert_array_equal(a.grasp.to_array(), b.grasp.to_array())


def test_bad_arguments_raise(scene, model) -> None:
    with pytest.raises(InputError, match="float"):
        plan((scene.depth * 1000).astype(np.uint16), scene.K, model=model)
    with pytest.raises(InputError, match="principal point"):
        plan(scene.depth[:200, :200], scene.K, model=model)
    with pytest.raises(InputError, match="color: expected the depth image's size"):
        plan(scene.depth, scene.K, scene.rgb[:100], model=model)
    with pytest.raises(ConfigError, match="search"):
        plan(scene.depth, scene.K, search="bfgs", model=model)
    with pytest.raises(ConfigError, match="budget"):
        plan(scene.depth, scene.K, budget=0, model=model)
    with pytest.raises(ConfigError, match="gripper_width"):
        PlannerConfig(gripper_width=0.2)
