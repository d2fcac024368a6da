"""An analytic box room: exact ray casting of a rotated, offset box room with box obstacles.

Used for analytic test fixtures and tiny examples, where expected numbers must be exact (floor
height, wall planes, room yaw, depth of a known pixel). The full procedural benchmark lives in
``gopi_geo.bench.generator``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gopi_geo.types import Camera, Pose, rot_z

# label ids in the rendered label image
FLOOR, CEILING, WALL0 = 1, 2, 3  # walls are 3..6 (-x, +x, -y, +y of the room frame); boxes 10 + i


@dataclass(frozen=True)
class Box:
    """A solid oriented box: bottom-centre pose in the room frame, size (sx, sy, sz) along its own axes."""

    pose: Pose
    size: tuple
    color: tuple = (150, 110, 70)

    @property
    def center(self) -> np.ndarray:
        return self.pose.t + np.array([0.0, 0.0, self.size[2] / 2.0])


@dataclass(frozen=True)
class BoxRoom:
    """A box room of size (Lx, Ly, H) metres, centred at the room-frame origin with the floor at z = 0,
    placed in the world by yaw (radians about z), offset (x, y) and floor_z."""

    size: tuple = (6.0, 5.0, 2.7)
    yaw: float = 0.0
    offset: tuple = (0.0, 0.0)
    floor_z: float = 0.0
    boxes: tuple = field(default_factory=tuple)

    @property
    def world_from_room(self) -> Pose:
        return Pose([self.offset[0], self.offset[1], self.floor_z], self.yaw)

    @property
    def ceiling_z(self) -> float:
        return self.floor_z + self.size[2]

    def polygon(self) -> np.ndarray:
        """(4, 2) floor outline in world xy, counter-clockwise."""
        lx, ly = self.size[0] / 2, self.size[1] / 2
        local = np.array([[-lx, -ly, 0], [lx, -ly, 0], [lx, ly, 0], [-lx, ly, 0]])
        return self.world_from_room.transform(local)[:, :2]

    def wall_planes(self) -> tuple[np.ndarray, np.ndarray]:
        """Inward unit normals (4, 3) and offsets (4,) with n·x = d on the wall faces (world)."""
        R = rot_z(self.yaw)
        n_local = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])
        lx, ly = self.size[0] / 2, self.size[1] / 2
        p_local = np.array([[-lx, 0, 0], [lx, 0, 0], [0, -ly, 0], [0, ly, 0]])
        n = n_local @ R.T
        p = self.world_from_room.transform(p_local)
        return n, np.einsum("ij,ij->i", n, p)

    def to_world(self, pose_room: Pose) -> Pose:
        """Room-frame pose -> world pose."""
        return self.world_from_room.compose(pose_room)

    def render(self, camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ray-cast the room. Returns depth (H, W) float32 metres along camera z, label (H, W) int32
        (FLOOR, CEILING, WALL0 + k, 10 + box index) and rgb (H, W, 3) uint8 with flat colours and
        Lambert-like shading."""
        H, W = camera.height, camera.width
        v, u = np.mgrid[0:H, 0:W]
        uv = np.stack([u, v], -1).reshape(-1, 2).astype(np.float64)
        inv = self.world_from_room.inverse()
        R_inv = rot_z(inv.yaw)
        o = inv.transform(camera.center)  # room frame
        d = camera.rays(uv) @ R_inv.T  # camera-z = 1 scaling, so the ray parameter is the depth
        half = np.array([self.size[0] / 2, self.size[1] / 2, self.size[2] / 2])
        c = np.array([0.0, 0.0, self.size[2] / 2])
        t_room, axis, sign = _slab_exit(o - c, d, half)
        label = np.where(axis == 2, np.where(sign > 0, CEILING, FLOOR), WALL0 + 2 * axis + (sign > 0))
        t = t_room
        for i, b in enumerate(self.boxes):
            Rb = rot_z(b.pose.yaw)
            ob = (o - b.center) @ Rb
            db = d @ Rb
            t_in = _slab_enter(ob, db, np.asarray(b.size, dtype=np.float64) / 2)
            hit = t_in < t
            t = np.where(hit, t_in, t)
            label = np.where(hit, 10 + i, label)
        depth = t.reshape(H, W).astype(np.float32)
        label = label.reshape(H, W).astype(np.int32)
        palette = {FLOOR: (170, 140, 110), CEILING: (235, 235, 230)}
        rgb = np.zeros((H, W, 3), np.float64)
        for lab in np.unique(label):
            if lab in palette:
                col = palette[lab]
            elif lab < 10:
                col = (200, 195, 185)
            else:
                col = self.boxes[lab - 10].color
            rgb[label == lab] = col
        shade = np.clip(1.0 - 0.06 * depth, 0.5, 1.0)[..., None]
        return depth, label, np.clip(rgb * shade, 0, 255).astype(np.uint8)


def _slab_exit(o, d, half):
    """Exit distance of rays (o (3,), d (N, 3)) from inside an axis-aligned box of half-size ``half``;
    also the exit axis (N,) and the sign (N,) of the exit face."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_pos = (half - o) / d
        t_neg = (-half - o) / d
    t_far = np.where(d > 0, t_pos, np.where(d < 0, t_neg, np.inf))
    axis = np.argmin(t_far, axis=1)
    t = t_far[np.arange(len(d)), axis]
    sign = np.sign(d[np.arange(len(d)), axis])
    return t, axis, sign


def _slab_enter(o, d, half):
    """Entry distance (N,) of rays (o (3,), d (N, 3)) into an axis-aligned box; inf where missed."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    lo = np.where(d == 0, np.where(np.abs(o) <= half, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(d == 0, np.where(np.abs(o) <= half, np.inf, -np.inf), np.maximum(t1, t2))
    t_in, t_out = lo.max(1), hi.min(1)
    return np.where((t_in <= t_out) & (t_in > 0), t_in, np.inf)


def look_at(eye, target, width: int = 160, height: int = 120, fov_x_deg: float = 90.0) -> Camera:
    """An OpenCV camera at ``eye`` (3,) looking at ``target`` (3,), world z up, square pixels with the
    principal point at the image centre ((W - 1) / 2, (H - 1) / 2)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], 1)
    T[:3, 3] = eye
    f = (width / 2.0) / np.tan(np.radians(fov_x_deg) / 2.0)
    K = np.array([[f, 0, (width - 1) / 2.0], [0, f, (height - 1) / 2.0], [0, 0, 1]])
    return Camera(K, T, width, height)


def box_mesh(size, color=(150, 110, 70)):
    """A trimesh box of ``size`` (sx, sy, sz) in the object frame (origin at the bottom centre)."""
    import trimesh

    m = trimesh.creation.box(extents=size)
    m.apply_translation([0, 0, size[2] / 2.0])
    m.visual.face_colors = np.array([*color, 255], np.uint8)
    return m


def example_case(width: int = 320, height: int = 240):
    """A small analytic insertion case: a cabinet in a rotated box room, masked by its bounding rectangle.

    Returns (Case, Reference). Used until the procedural generator writes the bundled example.
    """
    from gopi_geo import furniture
    from gopi_geo.io import Case, Reference
    from gopi_geo.types import SceneObservation

    size = (0.5, 0.9, 0.8)
    target = Box(Pose([2.7, 0.5, 0.0], np.pi), size, (120, 80, 60))  # back to the +x wall, facing -x
    room = BoxRoom((6.0, 5.0, 2.7), 0.4, (1.5, -2.0), 0.25, (Box(Pose([1.0, 2.0, 0.0], -np.pi / 2), (0.6, 1.6, 0.7)), target))
    w = room.world_from_room
    cam = look_at(w.transform([-2.2, -1.2, 1.6]), w.transform([1.8, 0.6, 0.4]), width, height, 80.0)
    depth, label, rgb = room.render(cam)
    rows, cols = np.nonzero(label == 11)
    mask = np.zeros(depth.shape, bool)
    mask[max(rows.min() - 4, 0):rows.max() + 5, max(cols.min() - 4, 0):cols.max() + 5] = True
    scene = SceneObservation(rgb, depth, mask, cam, name="example")
    prior = furniture.from_mesh(box_mesh(size, target.color), "cabinet", "floor", name="analytic cabinet")
    ref = Reference(room.to_world(target.pose), room.floor_z, room.ceiling_z, room.polygon(), room.yaw,
                    [{"category": "bed", "center": room.world_from_room.transform(room.boxes[0].center),
                      "size": list(room.boxes[0].size), "yaw": room.yaw + room.boxes[0].pose.yaw}],
                    "gopi_geo.bench.boxroom.example_case", scene.open_mask)
    return Case(scene, prior, "example"), ref


if __name__ == "__main__":
    import sys

    from gopi_geo.io import save_case

    case, ref = example_case()
    print(save_case(case, sys.argv[1] if len(sys.argv) > 1 else "runs/example_case", ref))
