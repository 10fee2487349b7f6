"""The simulated tabletop: floor, table, a Franka Panda, objects, and an RGB-D camera.

Two scene kinds (``SimConfig.scene``): ``"tabletop"``, one fixed camera over a large grey table (the shipped
model's training data), and ``"realistic"``, where each reset draws the camera, the table's size and height,
the floor's and table's look, furniture off the table, the arm's posture (in view or not) and whether the
depth goes through the depth-sensor model (:mod:`rtg.sim.sensor`); see :mod:`rtg.sim.realistic`.

Each :class:`World` owns one PyBullet ``BulletClient`` in DIRECT (headless) mode — never the implicit default
client — so several worlds coexist in one process. :meth:`World.reset` rebuilds the scene from scratch
(``resetSimulation``), which makes a scene a pure function of its seed: the same seed gives bit-identical
images whatever happened before.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rtg.errors import AssetError, ConfigError, SimulationError
from rtg.sim.camera import Camera
from rtg.sim.config import TABLE_CENTER_XY, TABLE_EXTENT, SimConfig
from rtg.sim.robot import PandaRobot
from rtg.sim.types import ObjectInfo, Observation

__all__ = ["World", "TABLE_EXTENT", "TABLE_CENTER_XY", "LIFT_HEIGHT", "HOLD_STEPS"]

TABLE_RGBA = (0.75, 0.75, 0.75, 1.0)
FLOOR_RGBA = (0.35, 0.35, 0.38, 1.0)
#: Grasp check: the object's lowest point at least this far above the table top (m) ...
LIFT_HEIGHT = 0.10
#: ... after holding it for this many simulation steps (2 s at 240 Hz).
HOLD_STEPS = 480


#: A scene whose objects cannot be placed or fall off the table is rebuilt (rng continuing) at most this often.
MAX_SCENE_ATTEMPTS = 5
#: Realistic scenes: camera draws per scene attempt, and arm postures tried per camera.
CAMERA_DRAWS = 40
POSE_DRAWS = 12
#: Realistic scenes: camera draws that keep one drawn tilt before a new tilt is drawn.
TILT_TRIES = 8
#: Realistic scenes: a posed gripper turns at most this far (rad) from the home posture about the vertical.
POSE_MAX_YAW = 0.6
#: Realistic scenes: the camera keeps at least this far (m) from every part of the robot.
EYE_CLEARANCE = 0.3
#: Realistic scenes: the robot counts as in view when it covers at least this fraction of the pixels.
ROBOT_IN_VIEW_FRACTION = 0.005


class _PlacementFailed(Exception):
    """Internal: this attempt's object placement failed; :meth:`World.reset` tries again."""


_HULLS: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def _hull_mesh(asset) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of an asset's collision vertices at its scale: vertices (V, 3) m and outward triangles (F, 3)."""
    key = f"{asset.name}@{asset.scale}"
    if key not in _HULLS:
        from scipy.spatial import ConvexHull

        from rtg.sim.objects import asset_vertices

        V = np.asarray(asset_vertices(asset), dtype=np.float64)
        hull = ConvexHull(V)
        tri = hull.simplices.copy()
        centre = V[hull.vertices].mean(axis=0)
        n = np.cross(V[tri[:, 1]] - V[tri[:, 0]], V[tri[:, 2]] - V[tri[:, 0]])
        flip = np.einsum("ij,ij->i", n, V[tri[:, 0]] - centre) < 0
        tri[flip] = tri[flip][:, ::-1]
        used = np.unique(tri)
        remap = np.full(len(V), -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        _HULLS[key] = (V[used], remap[tri])
    return _HULLS[key]


def _pybullet_data() -> str:
    import pybullet_data

    return pybullet_data.getDataPath()


class World:
    """A headless PyBullet world for reach-to-grasp episodes.

    Args:
        config: scene, camera and physics settings.

    Attributes:
        client: the world's own ``pybullet_utils.bullet_client.BulletClient`` (DIRECT), for power users.
        robot: the :class:`~rtg.sim.robot.PandaRobot` (None when ``config.with_robot`` is False).
        camera: the RGB-D :class:`~rtg.sim.camera.Camera`.
        objects: :class:`ObjectInfo` of the current scene (empty before :meth:`reset`).
        table_center_xy: (x, y) world centre of the current table top, metres (drawn in realistic scenes).
        table_extent: (x, y) half extents of the current table top, metres.
        table_id: body id of the supporting table; furniture_ids: bodies of floor-standing furniture and walls
            (realistic scenes), none of them objects.
        conditions: what the current scene drew (see :attr:`rtg.sim.types.Observation.conditions`).
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        import pybullet as pb
        from pybullet_utils.bullet_client import BulletClient

        self.config = config if config is not None else SimConfig()
        if not isinstance(self.config, SimConfig):
            raise ConfigError(f"World: expected a SimConfig, found {type(self.config).__name__}")
        self._assets = self._catalogue()  # fail fast on a bad split or missing assets
        self.client = BulletClient(connection_mode=pb.DIRECT)
        self._closed = False
        self.camera = Camera(self.config.camera)
        self.robot: PandaRobot | None = None
        self.objects: list[ObjectInfo] = []
        self.object_ids: list[int] = []
        self.table_id = -1
        self.floor_id = -1
        self.furniture_ids: list[int] = []
        self.table_center_xy: tuple[float, float] = TABLE_CENTER_XY
        self.table_extent: tuple[float, float] = TABLE_EXTENT
        self._table_height = float(self.config.table_height)
        self.conditions: dict = {}
        self._surfaces: dict = {}
        self._look: dict | None = None
        self._grid: np.ndarray | None = None
        self._light: tuple[float, float, float] = (0.3, -0.4, 1.0)
        self._sensor_on = False
        self._eye_probe = -1
        self._seed: int | None = None
        self._asset_of: dict = {}
        #: physics steps since the last reset (settling excluded); callbacks run after each step.
        self.steps = 0
        self.step_hooks: list = []
        self._noise_rng = np.random.default_rng(0)

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Disconnect the client; safe to call more than once."""
        if not self._closed:
            self._closed = True
            try:
                self.client.disconnect()
            except Exception:  # noqa: BLE001 - already gone
                pass

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass

    def _check_open(self) -> None:
        if self._closed:
            raise SimulationError("this World is closed")

    @property
    def table_height(self) -> float:
        """World z of the table top, metres (``SimConfig.table_height``; drawn per reset in realistic scenes)."""
        return self._table_height

    @property
    def seed(self) -> int | None:
        """Seed of the current scene (None before the first reset)."""
        return self._seed

    # ------------------------------------------------------------------ scene
    def _catalogue(self):
        if self.config.num_objects == 0 and self.config.objects is None:
            return []
        from rtg.sim.objects import list_assets

        assets = list_assets(self.config.object_split)
        if self.config.objects is not None:
            by_name = {a.name: a for a in assets}
            missing = [n for n in self.config.objects if n not in by_name]
            if missing:
                raise AssetError(
                    f"SimConfig.objects: unknown asset(s) {missing} in split {self.config.object_split!r} "
                    f"(e.g. {sorted(by_name)[:3]})"
                )
        for a in assets:
            if not a.urdf.exists():
                raise AssetError(f"object asset {a.name!r}: URDF {a.urdf} does not exist")
        return assets

    def reset(self, seed: int) -> Observation:
        """Build a new scene deterministically from ``seed`` and return its first observation.

        Floor, table, the Panda at its home posture, and ``num_objects`` objects dropped without overlap in
        the workspace and left to settle.
        """
        self._check_open()
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
            raise ConfigError(f"World.reset: seed must be an int, found {seed!r}")
        seed = int(seed)
        self._seed = seed
        rng = np.random.default_rng([seed, 0])
        self._noise_rng = np.random.default_rng([seed, 1])
        last: SimulationError | None = None
        for _ in range(MAX_SCENE_ATTEMPTS):  # the rng goes on, so a retry is as deterministic as the first try
            try:
                self._build_scene(rng)
                break
            except _PlacementFailed as exc:
                last = SimulationError(f"seed {seed}: {exc}")
        else:
            raise SimulationError(f"cannot build a scene in {MAX_SCENE_ATTEMPTS} attempts: {last}")
        self.steps = 0
        return self.capture()

    def _build_scene(self, rng: np.random.Generator) -> None:
        if self.config.scene == "realistic":
            self._build_realistic(rng)
            return
        c, cfg = self.client, self.config
        c.resetSimulation()
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(cfg.time_step)
        c.setPhysicsEngineParameter(
            numSolverIterations=cfg.solver_iterations, deterministicOverlappingPairs=1, enableFileCaching=1
        )
        data = _pybullet_data()
        self.floor_id = c.loadURDF(f"{data}/plane.urdf")
        c.changeVisualShape(self.floor_id, -1, rgbaColor=FLOOR_RGBA)
        self.table_id = self._make_box(
            (TABLE_EXTENT[0], TABLE_EXTENT[1], cfg.table_height / 2),
            (TABLE_CENTER_XY[0], TABLE_CENTER_XY[1], cfg.table_height / 2),
            TABLE_RGBA,
        )
        c.changeDynamics(self.table_id, -1, lateralFriction=0.8)
        self.robot = None
        if cfg.with_robot:
            self._make_box((0.12, 0.12, cfg.table_height / 2), (-0.02, 0.0, cfg.table_height / 2), (0.2, 0.2, 0.22, 1))
            urdf = f"{data}/franka_panda/panda.urdf"
            self.robot = PandaRobot(c, urdf, base_position=(0.0, 0.0, cfg.table_height), step_fn=self._step_once)
        self._asset_of = {}
        self._place_objects(rng)

    def _build_realistic(self, rng: np.random.Generator) -> None:
        """A realistic scene: drawn table, textured floor, furniture, robot posture, camera and sensor noise."""
        from rtg.sim import realistic as rl

        c, cfg, rc = self.client, self.config, self.config.realistic
        c.resetSimulation()
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(cfg.time_step)
        c.setPhysicsEngineParameter(
            numSolverIterations=cfg.solver_iterations, deterministicOverlappingPairs=1, enableFileCaching=1
        )
        self._eye_probe = c.createCollisionShape(c.GEOM_SPHERE, radius=EYE_CLEARANCE)
        table = rl.draw_table(rng, rc)
        self._table_height = table.height
        self.table_center_xy = (float(table.center_xy[0]), float(table.center_xy[1]))
        self.table_extent = (float(table.extent[0]), float(table.extent[1]))
        grid = rng.random((256, 256))
        self.floor_id, floor_look = rl.build_floor(c, rng)
        self.table_id, table_look = rl.build_table(c, table, rng)
        c.changeDynamics(self.table_id, -1, lateralFriction=0.8)
        self._surfaces = {self.floor_id: floor_look, self.table_id: table_look}
        data = _pybullet_data()
        self.robot = None
        self.furniture_ids = []
        if cfg.with_robot:
            h = table.height
            pedestal = self._make_box((0.12, 0.12, h / 2), (-0.02, 0.0, h / 2), (0.2, 0.2, 0.22, 1))
            self.furniture_ids.append(pedestal)
            self.robot = PandaRobot(c, f"{data}/franka_panda/panda.urdf", base_position=(0.0, 0.0, h),
                                    step_fn=self._step_once)
        (tx, ty), (ex, ey) = table.center_xy, table.extent
        x0, x1, y0, y1 = cfg.workspace
        margin = 0.06
        ws = (max(x0, tx - ex + margin), min(x1, tx + ex - margin),
              max(y0, ty - ey + margin), min(y1, ty + ey - margin))
        if not (ws[0] < ws[1] and ws[2] < ws[3]):
            raise _PlacementFailed(f"the workspace {cfg.workspace} misses the drawn table top")
        self._asset_of = {}
        self._place_objects(rng, workspace=ws, settle_budget=cfg.max_settle_steps)
        boxes = [(np.array(o.aabb_min), np.array(o.aabb_max)) for o in self.objects]
        centre = (np.mean([0.5 * (lo[:2] + hi[:2]) for lo, hi in boxes], axis=0) if boxes
                  else np.array([0.5 * (ws[0] + ws[1]), 0.5 * (ws[2] + ws[3])]))
        top = max([hi[2] for _, hi in boxes], default=table.height)
        want_robot = bool(rng.random() < rc.robot_in_view) and self.robot is not None
        posed = False
        tilt = 0.0
        # the tilt is kept for TILT_TRIES draws (so that the tilts a scene ends with stay uniform, not biased to
        # the views that fit most easily); the first half of the draws also insist on the robot in view or not
        # as drawn, the second half take what comes
        for k in range(CAMERA_DRAWS):
            if k % TILT_TRIES == 0:
                tilt = float(rng.uniform(*rc.tilt_deg))
            cam_cfg = rl.draw_camera(rng, rc, cfg.camera, centre, table.height, tilt=tilt)
            camera = Camera(cam_cfg)
            if not self._camera_ok(camera, boxes, table.height):
                continue
            if self.robot is not None:
                self.robot.home()
            posed = want_robot and self._pose_robot_in_view(rng, camera, top)
            if not (self._objects_unoccluded(camera) and self._robot_clear_of(camera.position)):
                continue
            if k < CAMERA_DRAWS // 2 and self.robot is not None and self._robot_seen(camera) != want_robot:
                continue
            break
        else:
            raise _PlacementFailed(f"no camera draw in {CAMERA_DRAWS} sees every object")
        self.camera = camera
        eye = camera.position
        target = np.asarray(cam_cfg.target)
        n_furniture = int(rng.integers(rc.distractors[0], rc.distractors[1] + 1))
        ids, surfaces = rl.build_furniture(c, rng, n_furniture, table, eye, target)
        self.furniture_ids += ids
        self._surfaces.update(dict(zip(ids, surfaces)))
        walls: list[int] = []
        if rng.random() < rc.walls:
            walls, wall_surface = rl.build_walls(c, rng, table, eye)
            self.furniture_ids += walls
            self._surfaces.update({w: wall_surface for w in walls})
        az, el = rng.uniform(-math.pi, math.pi), rng.uniform(math.radians(35), math.radians(80))
        self._light = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
        self._look = {
            "gain": tuple(float(g) for g in rng.uniform(0.85, 1.1) * rng.uniform(0.93, 1.07, 3)),
            "vignette": float(rng.uniform(0.1, 0.35)),
            "blur": float(rng.uniform(0.4, 0.9)),
            "noise": float(rng.uniform(1.0, 3.5)),
        }
        self._grid = grid
        self._sensor_on = bool(rng.random() < rc.noise) and cfg.sensor.enabled
        self.conditions = {
            "scene": "realistic",
            "camera_tilt_deg": float(cam_cfg.tilt_deg),
            "camera_distance": float(cam_cfg.distance),
            "camera_azimuth_deg": float(cam_cfg.azimuth_deg),
            "fy": float(cam_cfg.fy),
            "noise": self._sensor_on,
            "robot_posed": bool(posed),
            "table_height": float(table.height),
            "table_extent": list(self.table_extent),
            "distractors": len(ids),
            "walls": bool(walls),
        }

    def _robot_seen(self, camera: Camera) -> bool:
        """Whether the robot covers at least :data:`ROBOT_IN_VIEW_FRACTION` of a quarter-size render."""
        from dataclasses import replace

        c = camera.config
        small = Camera(replace(c, width=max(8, c.width // 4), height=max(8, c.height // 4), fy=c.fy / 4))
        body = small.render(self.client).body
        return bool(np.count_nonzero(body == self.robot.body_id) >= ROBOT_IN_VIEW_FRACTION * body.size)

    def _robot_clear_of(self, point: np.ndarray) -> bool:
        """No part of the robot within :data:`EYE_CLEARANCE` metres of ``point`` (3,)."""
        if self.robot is None:
            return True
        near = self.client.getClosestPoints(bodyA=self.robot.body_id, bodyB=-1, distance=0.0,
                                            collisionShapeB=self._eye_probe,
                                            collisionShapePositionB=[float(x) for x in point])
        return not near

    def _camera_ok(self, camera: Camera, boxes: list, table_height: float) -> bool:
        """The eye is at least :data:`EYE_CLEARANCE` from the robot at home and sees every object's box inside
        the image (3 % margin)."""
        from rtg.sim.realistic import objects_in_image

        if not self._robot_clear_of(camera.position):
            return False
        margin = 0.03 * camera.config.width
        return objects_in_image(camera.config, camera.T_world_cam, camera.K, boxes, margin)

    def _objects_unoccluded(self, camera: Camera) -> bool:
        """Of the rays from the eye to each object's box centre and four points of its top (inset by a quarter),
        at least two reach an object before anything else (the robot may hide part of an object, not all)."""
        if not self.objects:
            return True
        ends = []
        for o in self.objects:
            lo, hi = np.array(o.aabb_min), np.array(o.aabb_max)
            c = 0.5 * (lo + hi)
            q = 0.25 * (hi - lo)
            ends += [c] + [np.array([c[0] + sx * q[0], c[1] + sy * q[1], hi[2]]) for sx in (-1, 1) for sy in (-1, 1)]
        eye = camera.position.tolist()
        hits = self.client.rayTestBatch([eye] * len(ends), [e.tolist() for e in ends])
        obj = set(self.object_ids)
        seen = np.array([h[0] in obj or h[0] < 0 for h in hits]).reshape(len(self.objects), 5)
        return bool(np.all(seen.sum(axis=1) >= 2))

    def _pose_robot_in_view(self, rng: np.random.Generator, camera: Camera, top: float) -> bool:
        """Pose the arm (instantly, no physics) with its gripper 10–30 cm above the objects' tops, pointing down
        (turned at most :data:`POSE_MAX_YAW` from home about the vertical), on the ray of a pixel near an image
        border; clear of objects and table. Returns whether it worked."""
        robot = self.robot
        cfg = camera.config
        W, H = cfg.width, cfg.height
        for _ in range(POSE_DRAWS):
            side = int(rng.integers(4))
            f = rng.uniform(0.04, 0.25)
            along = rng.uniform(0.2, 0.8)
            u, v = [(along * W, (1 - f) * H), (along * W, f * H), (f * W, along * H), ((1 - f) * W, along * H)][side]
            start, end = camera.pixel_rays(np.array([[u, v]]))
            z = top + rng.uniform(0.10, 0.30)
            d = end[0] - start[0]
            if abs(d[2]) < 1e-6 or (z - start[0][2]) / d[2] <= 0:
                continue
            p = start[0] + d * (z - start[0][2]) / d[2]
            if not 0.30 <= math.hypot(p[0], p[1]) <= 0.78 or np.linalg.norm(p - start[0]) < 0.25:
                continue
            yaw = rng.uniform(-POSE_MAX_YAW, POSE_MAX_YAW)  # near the home posture's wrist: the reach starts here
            quat = self.client.getQuaternionFromEuler([math.pi, 0.0, float(yaw)])
            q = robot.ik(p, quat)
            reached, _ = robot.forward(q)
            if np.linalg.norm(reached - p) > 0.01:
                continue
            robot.set_joints(q[:7])
            clear = all(
                not self.client.getClosestPoints(robot.body_id, b, 0.02)
                for b in [self.table_id, *self.object_ids]
            )
            if clear:
                return True
            robot.home()
        return False

    def _make_box(self, half: Sequence[float], pos: Sequence[float], rgba: Sequence[float]) -> int:
        c = self.client
        col = c.createCollisionShape(c.GEOM_BOX, halfExtents=list(half))
        vis = c.createVisualShape(c.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba))
        return c.createMultiBody(0.0, col, vis, list(pos))

    def _choose_assets(self, rng: np.random.Generator):
        cfg = self.config
        if cfg.objects is not None:
            by_name = {a.name: a for a in self._assets}
            return [by_name[n] for n in cfg.objects]
        if cfg.num_objects == 0:
            return []
        idx = rng.choice(len(self._assets), size=cfg.num_objects, replace=len(self._assets) < cfg.num_objects)
        return [self._assets[i] for i in idx]

    def _place_objects(self, rng: np.random.Generator, workspace: tuple[float, float, float, float] | None = None,
                       settle_budget: int | None = None) -> None:
        from rtg.colors import COLOR_NAMES, PALETTE

        c, cfg = self.client, self.config
        table_height = self._table_height
        assets = self._choose_assets(rng)
        colors = [COLOR_NAMES[i % len(COLOR_NAMES)] for i in rng.permutation(max(len(COLOR_NAMES), len(assets)))]
        self.objects, self.object_ids = [], []
        x0, x1, y0, y1 = cfg.workspace if workspace is None else workspace
        placed: list[tuple[float, float, float]] = []
        bodies = []
        for k, asset in enumerate(assets):
            extent = np.asarray(getattr(asset, "extent", (0.07, 0.07, 0.07)), dtype=float)
            radius = 0.5 * float(np.hypot(extent[0], extent[1]))
            for _ in range(200):
                x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
                if all(math.hypot(x - px, y - py) > radius + pr + cfg.min_separation for px, py, pr in placed):
                    break
            else:
                raise _PlacementFailed(f"cannot place {len(assets)} objects apart in workspace {(x0, x1, y0, y1)}")
            placed.append((x, y, radius))
            upright = asset.name.startswith("primitives/")
            if upright:
                yaw = rng.uniform(-math.pi, math.pi)
                orn = c.getQuaternionFromEuler([0.0, 0.0, yaw])
            else:
                q = rng.standard_normal(4)
                orn = tuple(q / np.linalg.norm(q))
            z = table_height + 0.5 * float(np.linalg.norm(extent)) + 0.005
            body = self._load_object(asset, [x, y, z], orn)
            rgb = PALETTE[colors[k]]
            for link in range(-1, c.getNumJoints(body)):
                c.changeVisualShape(body, link, rgbaColor=[*rgb, 1.0])
            c.changeDynamics(
                body, -1, mass=float(asset.mass), lateralFriction=float(asset.friction),
                spinningFriction=0.001, rollingFriction=0.0001,
            )
            bodies.append((asset, body, colors[k]))
        self._settle([b for _, b, _ in bodies], budget=settle_budget)
        self._asset_of = {body: asset for asset, body, _ in bodies}
        for k, (asset, body, color) in enumerate(bodies):
            lo, hi = self.object_aabb(body)
            if lo[2] < table_height - 0.02:
                raise _PlacementFailed(f"object {asset.name!r} fell off the table while settling")
            self.objects.append(
                ObjectInfo(
                    id=k, name=asset.name, color=color, body_id=body, rgb=tuple(PALETTE[color]),
                    scale=float(asset.scale), mass=float(asset.mass), friction=float(asset.friction),
                    aabb_min=tuple(float(x) for x in lo), aabb_max=tuple(float(x) for x in hi),
                )
            )
            self.object_ids.append(body)

    def _load_object(self, asset, position: Sequence[float], orientation: Sequence[float]) -> int:
        """Load one asset; random_urdfs blobs become their convex hull for both collision and rendering.

        PyBullet collides a dynamic body's mesh as its convex hull but renders the concave visual mesh, so
        the camera would see surfaces the physics (and every ray cast) does not have. Building the body from
        the hull's vertices for both makes what the camera sees exactly what the fingers touch. The seed
        paper's primitives keep their URDFs, whose compound collision already follows the visual surface.
        """
        c = self.client
        try:
            if asset.name.startswith("primitives/"):
                return c.loadURDF(str(asset.urdf), list(position), list(orientation), globalScaling=float(asset.scale))
            verts, tris = _hull_mesh(asset)
            col = c.createCollisionShape(c.GEOM_MESH, vertices=verts.tolist())
            vis = c.createVisualShape(c.GEOM_MESH, vertices=verts.tolist(), indices=tris.ravel().tolist())
            body = c.createMultiBody(float(asset.mass), col, vis, list(position), list(orientation))
            c.changeDynamics(body, -1, collisionMargin=1e-4)
            return body
        except Exception as exc:  # pybullet.error
            raise AssetError(f"cannot load object asset {asset.name!r} from {asset.urdf}: {exc}") from exc

    def _settle(self, bodies: list[int], budget: int | None = None) -> None:
        """Step until the objects rest (linear < 1 mm/s, angular < 0.01 rad/s) or the step budget runs out.

        The tabletop scene checks up to ``max_settle_steps − settle_steps`` times, 24 steps apart (as it always
        has); ``budget`` instead caps the total number of steps (realistic scenes: ``max_settle_steps``).
        """
        c, cfg = self.client, self.config
        for _ in range(cfg.settle_steps):
            c.stepSimulation()
        checks = cfg.max_settle_steps - cfg.settle_steps
        if budget is not None:
            checks = max(0, (budget - cfg.settle_steps) // 24)
        for _ in range(checks):
            moving = False
            for b in bodies:
                lin, ang = c.getBaseVelocity(b)
                if np.linalg.norm(lin) > 1e-3 or np.linalg.norm(ang) > 1e-2:
                    moving = True
                    break
            if not moving:
                return
            for _ in range(24):
                c.stepSimulation()

    # ------------------------------------------------------------------ sensing and stepping
    def capture(self) -> Observation:
        """Render the current state: RGB-D, object segmentation, camera model, and the object list."""
        self._check_open()
        realistic = self.config.scene == "realistic"
        if realistic:
            frame = self.camera.render(self.client, light_direction=self._light, shadow=True)
        else:
            frame = self.camera.render(self.client)
        seg = np.full(frame.body.shape, -1, dtype=np.int32)
        for info in self.objects:
            seg[frame.body == info.body_id] = info.id
        rgb = frame.rgb
        if realistic:
            from rtg.sim.realistic import texture_and_expose

            rgb = texture_and_expose(frame.rgb, frame.body, frame.depth, self.camera.K, self.camera.T_world_cam,
                                     self._surfaces, self._grid, self._look, self._noise_rng)
        if realistic and self._sensor_on:
            depth = self.config.sensor.apply(frame.depth, self.camera.K, self._noise_rng)
        else:
            depth = self.camera.add_noise(frame.depth, self._noise_rng)
        if realistic:  # where the render hit nothing (beyond the room, the far plane) a sensor measures nothing
            depth = np.where(frame.body < 0, np.float32(self.config.sensor.hole_value), depth).astype(np.float32)
        return Observation(
            rgb=rgb, depth=depth, seg=seg, K=self.camera.K.copy(), T_world_cam=self.camera.T_world_cam.copy(),
            objects=list(self.objects), table_height=self.table_height, table_center_xy=self.table_center_xy,
            table_extent=self.table_extent, conditions=self._conditions(frame.body),
        )

    def _conditions(self, body: np.ndarray) -> dict:
        """This frame's conditions: the scene's draws and whether the robot is in view now."""
        cam = self.camera.config
        out = dict(self.conditions) if self.conditions else {
            "scene": self.config.scene, "camera_tilt_deg": float(cam.tilt_deg), "camera_distance": float(cam.distance),
            "camera_azimuth_deg": float(cam.azimuth_deg), "fy": float(cam.fy),
            "noise": bool(cam.depth_noise_std > 0 or cam.depth_noise_scale > 0), "robot_posed": False,
            "table_height": self.table_height, "table_extent": list(self.table_extent), "distractors": 0,
            "walls": False,
        }
        px = int(np.count_nonzero(body == self.robot.body_id)) if self.robot is not None else 0
        out["robot_pixels"] = px
        out["robot_in_view"] = px >= ROBOT_IN_VIEW_FRACTION * body.size
        return out

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps of ``config.time_step``."""
        self._check_open()
        for _ in range(int(n)):
            self._step_once()

    def _step_once(self) -> None:
        self.client.stepSimulation()
        self.steps += 1
        for hook in self.step_hooks:
            hook(self)

    def add_step_hook(self, hook) -> None:
        """Call ``hook(world)`` after every physics step from now on (e.g. a video recorder)."""
        self.step_hooks.append(hook)

    def object_pose(self, body_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Base position (3,) and quaternion (4,) of a body, world frame."""
        p, q = self.client.getBasePositionAndOrientation(int(body_id))
        return np.array(p), np.array(q)

    def object_aabb(self, body_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Tight world AABB (lo (3,), hi (3,)) of a scene object from its mesh vertices, metres.

        PyBullet's ``getAABB`` of a rotated compound body can be centimetres too large, so objects placed by
        :meth:`reset` use :func:`rtg.sim.objects.world_aabb`; other bodies fall back to ``getAABB``.
        """
        asset = self._asset_of.get(int(body_id))
        if asset is None:
            lo, hi = self.client.getAABB(int(body_id))
            return np.array(lo), np.array(hi)
        from rtg.sim.objects import world_aabb

        return world_aabb(self.client, int(body_id), asset)

    def object_bottom(self, body_id: int) -> float:
        """World z of the lowest point of a body, metres (tight for scene objects, see :meth:`object_aabb`)."""
        return float(self.object_aabb(body_id)[0][2])

    def is_grasped(self, body_id: int, hold_steps: int = HOLD_STEPS) -> bool:
        """The grasp check: hold for ``hold_steps`` steps, then the object must be ≥ 10 cm above the table
        (its lowest point) and touch both fingers."""
        self._check_open()
        if self.robot is None:
            raise SimulationError("World.is_grasped needs the robot (SimConfig.with_robot=True)")
        self.step(hold_steps)
        lifted = self.object_bottom(body_id) >= self.table_height + LIFT_HEIGHT
        left, right = self.robot.finger_contacts(body_id)
        return bool(lifted and left > 0 and right > 0)

    def num_bodies(self) -> int:
        """Number of bodies in the client (for leak checks)."""
        return int(self.client.getNumBodies())
