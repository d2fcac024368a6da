"""One scene -> 1-3 insertion cases (scene RGB-D + mask M, furniture prior, reference.json).

Determinism: a scene is a pure function of (seed, split, scene index); everything random is drawn
from ``np.random.default_rng(SeedSequence([seed, split_id, scene, attempt, ...]))``. The scene mesh
and its RaycastingScene are built once and reused for every view.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Point
from shapely.ops import unary_union
from shapely.prepared import prep

from gopi_geo.io import Case, Reference
from gopi_geo.types import Camera, FurniturePrior, FurnitureView, Pose, SceneObservation, wrap_angle

from . import __version__
from . import furniture_models as fm
from . import sensors
from .sensors import SensorModels
from .layout import Layout, furnish
from .mesh import Mesh, concat
from .render import Renderer
from .mesh import MAT_FABRIC, MAT_PLAID, MAT_PLAIN, MAT_STRIPES, MAT_TILES, MAT_WOOD, with_materials
from .rooms import FLOOR_STONES, ROOM_TYPES, Room, open_doorways, room_mesh, sample_room

SPLITS = ("train", "val", "test")
ANCHORS = {"bedroom": {"bed"}, "living_room": {"sofa"}, "dining_room": {"dining_table", "round_table"}, "study": {"desk"}}


@dataclass(frozen=True)
class GeneratorConfig:
    """Generator settings. Thresholds are fractions of the image area, so they do not depend on resolution."""

    width: int = 640
    height: int = 480
    object_resolution: int = 256
    n_object_views: int = 3
    noise: bool = False
    with_mesh: bool = False
    hfov_deg: tuple = (55.0, 75.0)            # horizontal field of view range (fx = fy)
    eye_height: tuple = (1.3, 1.75)           # camera height above the floor, metres
    pitch_deg: tuple = (5.0, 40.0)            # downward pitch range
    # discard rules for a candidate sample
    min_visible_frac: float = 0.008           # target's visible pixels / image pixels
    min_visible_ratio: float = 0.35           # visible pixels / full unoccluded silhouette (also outside the frame)
    max_mask_frac: float = 0.5                # area of M / image area
    max_near_frac: float = 0.1                # pixels closer than 0.4 m / image pixels (camera hugging a wall)
    pad_range: tuple = (0.02, 0.08)           # padding of M per side, fraction of the instance box side
    # what real captures and users add (all off by default: the f3d-v1 preset; see presets.py)
    sensors: tuple = ()                       # depth sensor models drawn per case (sensors.SENSORS); () = exact
    mask_model: str = "tight"                 # "tight": pad_range on every side; "rough": hand-drawn (sensors.rough_rect)
    rough_pad: tuple = (0.0, 0.3)             # rough: each side's padding, share of the box side ...
    rough_tight_p: float = 0.25               # ... a quarter of the masks cut into the object on one side ...
    rough_tight: tuple = (0.02, 0.06)         # ... by this share
    sensor_models: SensorModels = field(default_factory=SensorModels)  # the sensors' parameters
    principal_point_offset: float = 0.0       # true cx, cy off the image centre by up to this share of the size
    gravity_error_deg: float = 0.0            # reported camera pose tilted by up to this (about the target's contact)
    focal_error: float = 0.0                  # reported focal length off by up to this share
    pp_error_px: float = 0.0                  # reported principal point off by up to this many pixels
    # harder scene content (all off by default: f3d-v1; each draws from its own stream, see build_scene)
    clutter: float = 0.0                      # clutter density (clutter.add_clutter): floor things, rugs, plants, tops, walls
    textures: bool = False                    # tiled floors, striped wallpaper, wood grain, checked fabric, patterned rugs
    open_door_p: float = 0.0                  # each door: an open doorway onto a neighbouring room (rooms.open_doorways)
    reshape_p: float = 0.0                    # a room: one corner chamfered or one wall slanted (rooms.reshape)
    angled: bool = False                      # more furniture off the room axes (layout.furnish)
    tries_per_view: int = 40
    nthreads: int = 0                          # open3d ray-casting threads (0 = all)

    def __post_init__(self):
        from gopi_geo.errors import GopiInputError

        if self.mask_model not in ("tight", "rough"):
            raise GopiInputError("mask_model", f"must be 'tight' or 'rough', got {self.mask_model!r}")
        unknown = [x for x in self.sensors if x not in sensors.SENSORS]
        if unknown:
            raise GopiInputError("sensors", f"unknown {unknown}; known: {', '.join(sensors.SENSORS)}")


@dataclass
class SceneWorld:
    room: Room
    layout: Layout
    poses: list            # world Pose per item
    renderer: Renderer
    room_type: str
    attempt: int
    obj_renderers: dict = field(default_factory=dict)
    clutter: list = field(default_factory=list)   # clutter.Clutter pieces (instance ids CLUTTER_ID + j)
    no_target: set = field(default_factory=set)   # items with clutter on their top: never the target


CLUTTER_ID = 10000  # clutter's instance ids start here (furniture: 0.., structure -1)
# the streams of the hard preset's scene content: _rng(seed, split, scene, attempt, key)
RNG_SHAPE, RNG_DOORS, RNG_CLUTTER, RNG_TEXTURE = 3000, 3100, 3200, 3300


def _texture(room: Room, items, clutter, rng) -> None:
    """Textured materials (the hard preset): 40% tiled floors, 35% striped wallpaper; per item, wood
    grain on its wooden faces (60%) and checked fabric (30%)."""
    if rng.random() < 0.4:
        room.floor_material, room.floor_color = MAT_TILES, FLOOR_STONES[rng.integers(len(FLOOR_STONES))]
    if rng.random() < 0.35:
        room.wall_material = MAT_STRIPES
    for it in items:
        mat = it.mesh.materials.copy()
        c = it.mesh.colors.astype(int)
        if rng.random() < 0.6:
            woody = (mat == MAT_PLAIN) & (c[:, 0] > c[:, 1] + 12) & (c[:, 1] > c[:, 2] + 8)
            mat[woody] = MAT_WOOD
        if rng.random() < 0.3:
            mat[mat == MAT_FABRIC] = MAT_PLAID
        it.mesh = with_materials(it.mesh, mat)


def _rng(*keys) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(k) for k in keys]))


def build_scene(seed: int, split: str, scene: int, attempt: int = 0, cfg: GeneratorConfig = GeneratorConfig()) -> SceneWorld:
    sid = SPLITS.index(split)
    rng = _rng(seed, sid, scene, attempt, 0)
    room_type = ROOM_TYPES[int(rng.integers(len(ROOM_TYPES)))]
    room = sample_room(rng, room_type, _rng(seed, sid, scene, attempt, RNG_SHAPE) if cfg.reshape_p else None, cfg.reshape_p)
    if cfg.open_door_p:
        open_doorways(room, _rng(seed, sid, scene, attempt, RNG_DOORS), cfg.open_door_p, cfg.textures)
    L = furnish(room, rng, cfg.angled)
    clutter = []
    if cfg.clutter:
        from .clutter import add_clutter

        clutter = add_clutter(L, _rng(seed, sid, scene, attempt, RNG_CLUTTER), cfg.clutter)
    if cfg.textures:
        _texture(room, L.items, clutter, _rng(seed, sid, scene, attempt, RNG_TEXTURE))
    R, t = room.R, room.t
    meshes = [room_mesh(room).transformed(R, t)]
    inst = [np.full(meshes[0].n_faces, -1, np.int32)]
    poses = []
    for k, it in enumerate(L.items):
        p = Pose(R @ np.array([it.x, it.y, it.z]) + t, room.yaw + it.yaw)
        poses.append(p)
        m = it.mesh.transformed(p.matrix[:3, :3], p.t)
        meshes.append(m)
        inst.append(np.full(m.n_faces, k, np.int32))
    for j, c in enumerate(clutter):
        meshes.append(c.mesh.transformed(R, t))
        inst.append(np.full(c.mesh.n_faces, CLUTTER_ID + j, np.int32))
    renderer = Renderer(concat(meshes), np.concatenate(inst), R, t, nthreads=cfg.nthreads)
    return SceneWorld(room, L, poses, renderer, room_type, attempt, clutter=clutter,
                      no_target={c.on for c in clutter if c.on is not None})


def _look_camera(center, yaw, pitch, fx, cfg: GeneratorConfig, pp=(0.0, 0.0)) -> Camera:
    f = np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)])
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(f, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, f], 1)
    T[:3, 3] = center
    K = np.array([[fx, 0, (cfg.width - 1) / 2 + pp[0]], [0, fx, (cfg.height - 1) / 2 + pp[1]], [0, 0, 1.0]])
    return Camera(K, T, cfg.width, cfg.height)


def _object_renderer(W: SceneWorld, k: int, cfg) -> Renderer:
    if k not in W.obj_renderers:
        it, p = W.layout.items[k], W.poses[k]
        m = it.mesh.transformed(p.matrix[:3, :3], p.t)
        W.obj_renderers[k] = Renderer(m, np.zeros(m.n_faces, np.int32), nthreads=cfg.nthreads)
    return W.obj_renderers[k]


def _full_silhouette(W: SceneWorld, k: int, cam: Camera, cfg) -> float:
    """Pixels the unoccluded target would cover on an image plane extended by 50% on every side."""
    r = _object_renderer(W, k, cfg)
    uv, z = cam.project(r.mesh.vertices)
    uv = uv[z > 0.05]
    if len(uv) == 0:
        return 0.0
    lo = np.maximum(np.floor(uv.min(0)), [-cam.width / 2, -cam.height / 2])
    hi = np.minimum(np.ceil(uv.max(0)), [1.5 * cam.width, 1.5 * cam.height])
    if np.any(hi <= lo):
        return 0.0
    area = float(np.prod(hi - lo))
    step = max(1, int(np.sqrt(area / 12000.0)))
    uu, vv = np.meshgrid(np.arange(lo[0], hi[0] + 1, step), np.arange(lo[1], hi[1] + 1, step))
    dirs = cam.rays(np.stack([uu.ravel(), vv.ravel()], -1))
    _, face, _ = r.cast(cam.center, dirs)
    return float((face >= 0).sum() * step * step)


def _sample_camera(W: SceneWorld, k: int, rng, cfg, free, rng_real=None) -> Camera | None:
    room, it = W.room, W.layout.items[k]
    size = it.size
    local_c = np.array([it.x, it.y, it.z + size[2] / 2])
    diag = float(np.linalg.norm(size))
    dmin, dmax = max(0.9, 0.9 * diag), max(3.0, 2.6 * diag)
    x0, y0, x1, y1 = room.shape.bounds
    for _ in range(30):
        xy = rng.uniform([x0, y0], [x1, y1])
        dist = np.hypot(*(xy - local_c[:2]))
        if not (dmin <= dist <= dmax) or not free.contains(Point(xy)):
            continue
        h = rng.uniform(*cfg.eye_height)
        look = local_c + np.r_[rng.uniform(-0.25, 0.25, 2), rng.uniform(-0.15, 0.15)]
        d = look - np.r_[xy, h]
        yaw = np.arctan2(d[1], d[0]) + rng.normal(0, 0.22)
        pitch = np.clip(np.arctan2(-d[2], np.hypot(d[0], d[1])) + rng.normal(0, 0.05), *np.radians(cfg.pitch_deg))
        hfov = np.radians(rng.uniform(*cfg.hfov_deg))
        fx = (cfg.width / 2) / np.tan(hfov / 2)
        center = room.R @ np.r_[xy, h] + room.t
        pp = (0.0, 0.0)
        if cfg.principal_point_offset and rng_real is not None:  # its own stream: the f3d-v1 draws stay as they were
            pp = tuple(rng_real.uniform(-1, 1, 2) * cfg.principal_point_offset * np.array([cfg.width, cfg.height]))
        return _look_camera(center, room.yaw + yaw, pitch, fx, cfg, pp)
    return None


def _object_views(mesh: Mesh, cfg: GeneratorConfig) -> list[FurnitureView]:
    """cfg.n_object_views canonical views of the object (object frame) at cfg.object_resolution."""
    r = Renderer(mesh, np.zeros(mesh.n_faces, np.int32), nthreads=cfg.nthreads)
    lo, hi = mesh.bounds
    c = (lo + hi) / 2
    rad = float(np.linalg.norm(hi - lo) / 2)
    fov = np.radians(50.0)
    dist = rad / np.sin(fov / 2) * 1.05
    S = cfg.object_resolution
    f = (S / 2) / np.tan(fov / 2)
    K = np.array([[f, 0, (S - 1) / 2], [0, f, (S - 1) / 2], [0, 0, 1.0]])
    azel = [(30.0, 25.0), (-60.0, 20.0), (150.0, 30.0), (-150.0, 15.0), (90.0, 35.0), (0.0, 10.0)]
    views = []
    for az, el in azel[:cfg.n_object_views]:
        a, e = np.radians(az), np.radians(el)
        eye = c + dist * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        fwd = (c - eye) / np.linalg.norm(c - eye)
        x = np.cross(fwd, [0, 0, 1.0])
        x /= np.linalg.norm(x)
        T = np.eye(4)
        T[:3, :3] = np.stack([x, np.cross(fwd, x), fwd], 1)
        T[:3, 3] = eye
        cam = Camera(K, T, S, S)
        uv, _ = cam.project(mesh.vertices)
        win = (np.floor(uv.min(0)[0]) - 1, np.floor(uv.min(0)[1]) - 1, np.ceil(uv.max(0)[0]) + 1, np.ceil(uv.max(0)[1]) + 1)
        rgb, depth, inst, _ = r.render(cam, window=win)
        views.append(FurnitureView(rgb, depth, inst >= 0, cam))
    return views


def _noisy(depth, inc, rng):
    """Depth-dependent Gaussian noise (sigma = 1.2 mm + 1.9 mm * (z - 0.4 m)^2), holes at grazing
    incidence (|cos| < 0.12) and 1% random dropout."""
    z = depth.astype(np.float64)
    sig = 0.0012 + 0.0019 * (z - 0.4) ** 2
    out = z + rng.normal(0, 1, z.shape) * sig
    out[(inc < 0.12) | (rng.random(z.shape) < 0.01) | (depth <= 0)] = 0.0
    return out.astype(np.float32)


def _box_json(W: SceneWorld, k: int) -> dict:
    it, p = W.layout.items[k], W.poses[k]
    s = it.size
    return {"category": it.category, "center": (p.t + np.array([0, 0, s[2] / 2])).tolist(), "size": s.tolist(), "yaw": float(p.yaw)}


def make_view(W: SceneWorld, seed: int, split: str, scene: int, view: int, cfg: GeneratorConfig, used: set):
    """Try to make insertion sample ``view`` of the scene. Returns (Case, Reference, target index) or None."""
    sid = SPLITS.index(split)
    rng = _rng(seed, sid, scene, W.attempt, 1000 + view)
    rng_real = _rng(seed, sid, scene, W.attempt, 2000 + view)  # the hard preset's draws, apart from the others
    items = W.layout.items
    obstacles = unary_union([it.footprint(0.3) for it in items] + [c.footprint(0.2) for c in W.clutter if c.kind in ("floor", "plant")]) \
        if items else None
    region = W.room.shape.buffer(-0.35)
    if obstacles is not None:
        region = region.difference(obstacles)
    free = prep(region)
    ok = [k for k in range(len(items)) if k not in W.no_target] or list(range(len(items)))
    cand = [k for k in ok if k not in used] or ok
    npx = cfg.width * cfg.height
    for tries in range(cfg.tries_per_view):
        k = int(cand[rng.integers(len(cand))])
        cam = _sample_camera(W, k, rng, cfg, free, rng_real)
        if cam is None:
            continue
        # quick preview at 1/16 of the rays: reject hopeless cameras before the full render
        _, d4, i4, _ = W.renderer.render(cam, shade=False, stride=4)
        if (i4 == k).mean() < 0.6 * cfg.min_visible_frac or np.mean((d4 > 0) & (d4 < 0.4)) > cfg.max_near_frac:
            continue
        rgb, depth, inst, inc = W.renderer.render(cam)
        m = inst == k
        vis = int(m.sum())
        if vis < cfg.min_visible_frac * npx or np.mean((depth > 0) & (depth < 0.4)) > cfg.max_near_frac:
            continue
        full = _full_silhouette(W, k, cam, cfg)
        ratio = vis / max(full, 1.0)
        if ratio < cfg.min_visible_ratio:
            continue
        rows, cols = np.flatnonzero(m.any(1)), np.flatnonzero(m.any(0))
        v0, v1, u0, u1 = rows[0], rows[-1], cols[0], cols[-1]
        pu, pv = (u1 - u0 + 1), (v1 - v0 + 1)
        pad = rng.uniform(*cfg.pad_range, 4)
        if cfg.mask_model == "rough":
            u0, v0, u1, v1 = sensors.rough_rect((u0, v0, u1, v1), (cfg.width, cfg.height), rng_real, cfg.rough_pad,
                                                cfg.rough_tight_p, cfg.rough_tight)
        else:
            u0 = int(max(0, np.floor(u0 - pad[0] * pu - 1)))
            u1 = int(min(cfg.width - 1, np.ceil(u1 + pad[1] * pu + 1)))
            v0 = int(max(0, np.floor(v0 - pad[2] * pv - 1)))
            v1 = int(min(cfg.height - 1, np.ceil(v1 + pad[3] * pv + 1)))
        if (u1 - u0 + 1) * (v1 - v0 + 1) > cfg.max_mask_frac * npx:
            continue
        M = np.zeros((cfg.height, cfg.width), bool)
        M[v0:v1 + 1, u0:u1 + 1] = True
        open_mask = bool(u0 == 0 or v0 == 0 or u1 == cfg.width - 1 or v1 == cfg.height - 1)
        d = _noisy(depth, inc, rng) if cfg.noise else depth
        sensor = str(rng_real.choice(cfg.sensors)) if cfg.sensors else ("noise" if cfg.noise else "exact")
        if cfg.sensors:
            d = sensors.sensor_depth(depth, inc, sensor, rng_real, cfg.sensor_models)
        reported = cam
        if cfg.gravity_error_deg:
            reported = sensors.tilted_camera(reported, W.poses[k].t, cfg.gravity_error_deg, rng_real)
        if cfg.focal_error or cfg.pp_error_px:
            reported = sensors.reported_intrinsics(reported, cfg.focal_error, cfg.pp_error_px, rng_real)
        scene_obs = SceneObservation(rgb, d, M, reported, name="")
        it = items[k]
        views = _object_views(it.mesh, cfg)
        pts, cols_ = views[0].points()
        prior = FurniturePrior(pts, cols_, it.category, fm.SUPPORT[it.category], views,
                               mesh=it.mesh.to_trimesh() if cfg.with_mesh else None, name=f"{it.category}")
        room = W.room
        ref = Reference(
            pose=W.poses[k], floor_z=room.floor_z, ceiling_z=room.ceiling_z, room_polygon=room.world_polygon(),
            room_axis_yaw=float(wrap_angle(room.yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4),
            objects=[_box_json(W, j) for j in range(len(items)) if j != k] + [_clutter_json(W, c) for c in W.clutter if c.kind != "rug"],
            source=f"gopi-geo procedural Front3D-Insertion-style generator v{__version__} (seed {seed}, {split} scene {scene}, view {view})",
            open_mask=open_mask,
            extra={"generator_version": __version__, "seed": int(seed), "split": split, "scene_id": f"{split}_{scene:06d}",
                   "scene_index": int(scene), "view_index": int(view), "scene_attempt": int(W.attempt), "room_type": W.room_type,
                   "category": it.category, "support": fm.SUPPORT[it.category], "target_box": _box_json(W, k),
                   "target_instance": int(k), "camera_tries": tries + 1,
                   "mask_rect": [u0, v0, u1, v1], "visible_pixels": vis, "visible_ratio": round(float(ratio), 4),
                   "free_orientation": bool(it.free), "noise": bool(cfg.noise), "wall_thickness": float(room.wall_thickness),

                   "openings": [_opening_json(room, o) for o in room.openings]})
        if W.clutter:
            ref.extra["clutter"] = len(W.clutter)
        if reported is not cam or cfg.sensors or cfg.mask_model != "tight":  # f3d-v1 references stay as they were
            ref.extra.update({"sensor": sensor, "mask_model": cfg.mask_model,
                              "true_camera": {"K": cam.K.tolist(), "T_world_from_camera": cam.T_world_from_camera.tolist()}})
        return Case(scene_obs, prior, ""), ref, k, {"rgb": rgb, "object_mask": m}  # truth: the benchmark's only (truth.py)
    return None


def _opening_json(room: Room, o) -> dict:
    p0, p1, nin = room.walls()[o.wall]
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    a, b = room.to_world_xy(p0 + d * o.s0), room.to_world_xy(p0 + d * o.s1)
    out = {"kind": o.kind, "p0": a.tolist(), "p1": b.tolist(), "z0": room.floor_z + o.z0, "z1": room.floor_z + o.z1}
    if not o.leaf:  # an open doorway (the hard preset); f3d-v1 references stay as they were
        out["open"] = True
    return out


def _clutter_json(W: SceneWorld, c) -> dict:
    """A clutter piece's oriented box in the world, like the furniture's (category clutter_<kind>)."""
    room = W.room
    centre = room.R @ np.array([c.x, c.y, c.z + c.size[2] / 2]) + room.t
    return {"category": f"clutter_{c.kind}", "center": centre.tolist(), "size": np.asarray(c.size, float).tolist(),
            "yaw": float(room.yaw + c.yaw)}


def generate_scene(seed: int, split: str, scene: int, n_views: int, cfg: GeneratorConfig = GeneratorConfig(), max_attempts: int = 6,
                   truth: bool = False):
    """All ``n_views`` samples of one scene: list of (Case, Reference), or with ``truth`` of (Case, Reference,
    {"rgb": (H, W, 3) uint8 unmasked image, "object_mask": (H, W) bool target's visible pixels}). A scene
    whose views cannot all be made is regenerated (attempt + 1), deterministically."""
    for attempt in range(max_attempts):
        W = build_scene(seed, split, scene, attempt, cfg)
        cats = {it.category for it in W.layout.items}
        if len(W.layout.items) < 3 or not cats & ANCHORS[W.room_type]:  # a room without its main furniture
            continue
        out, used = [], set()
        for v in range(n_views):
            r = make_view(W, seed, split, scene, v, cfg, used)
            if r is None:
                break
            used.add(r[2])
            out.append(r[:2] + ((r[3],) if truth else ()))
        if len(out) == n_views:
            return out
    raise RuntimeError(f"could not generate {split} scene {scene} (seed {seed}) in {max_attempts} attempts")
