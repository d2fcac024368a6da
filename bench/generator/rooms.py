"""Procedural rooms: rectangular and L-shaped floor plans with thick walls, floor, ceiling, doors
and windows, placed in the world with an arbitrary yaw, xy offset and floor height. The hard
preset adds chamfered corners and slanted walls (``reshape``), open doorways that show a
neighbouring room (``open_doorways``) and textured floors and walls.

Everything is built in the room's local frame (x, y along the walls, z = 0 on the floor) and moved
to the world by ``Room.R`` / ``Room.t``: world = R @ local + t. Units: metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon, box as sbox

from . import furniture_models as fm
from .mesh import MAT_GLASS, MAT_PLANKS, MAT_PLAIN, MAT_STRIPES, MAT_TILES, Mesh, _colored, box, concat, quad

ROOM_TYPES = ("bedroom", "living_room", "dining_room", "study")
# (min, max) of the bounding rectangle's sides, metres
ROOM_SIZES = {"bedroom": ((3.0, 5.0), (3.0, 5.5)), "living_room": ((4.0, 7.0), (3.6, 6.0)),
              "dining_room": ((3.4, 5.5), (3.2, 5.0)), "study": ((2.8, 4.5), (2.8, 4.2))}
WALL_PAINTS = np.array([[236, 232, 222], [222, 228, 232], [214, 200, 180], [200, 212, 196], [238, 224, 214], [190, 196, 206]])
FLOOR_WOODS = np.array([[168, 128, 88], [196, 160, 118], [120, 88, 60], [150, 150, 146], [210, 190, 160]])
FLOOR_STONES = np.array([[205, 200, 190], [160, 155, 150], [120, 118, 115], [215, 195, 170], [90, 85, 80], [235, 232, 225]])


@dataclass
class Opening:
    """A hole in wall ``wall``: along-wall interval [s0, s1] and height interval [z0, z1] (local)."""

    wall: int
    kind: str  # "door" | "window"
    s0: float
    s1: float
    z0: float
    z1: float
    leaf: bool = True  # False: an open doorway (no door leaf) into a neighbouring room


@dataclass
class Neighbour:
    """A room seen through an open doorway: its floor rectangle (local frame, outside the room's
    walls) at height ``floor_z`` above the room's floor (always 0: the same floor), and its mesh
    (floor, ceiling, three walls, maybe one piece of furniture), local frame."""

    opening: int
    polygon: np.ndarray
    floor_z: float
    mesh: Mesh


@dataclass
class Room:
    room_type: str
    polygon: np.ndarray  # (N, 2) local, counter-clockwise, inner wall faces
    rects: list          # [(x0, y0, x1, y1)] disjoint rectangles whose union is the floor
    height: float        # ceiling height above the floor
    wall_thickness: float
    yaw: float           # world yaw of the local x axis
    offset: np.ndarray   # (2,) world xy of the local origin
    floor_z: float       # world z of the floor
    openings: list = field(default_factory=list)
    wall_color: np.ndarray = None
    floor_color: np.ndarray = None
    floor_material: int = MAT_PLANKS
    wall_material: int = MAT_PLAIN
    neighbours: list = field(default_factory=list)

    @property
    def R(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def t(self) -> np.ndarray:
        return np.array([self.offset[0], self.offset[1], self.floor_z])

    @property
    def ceiling_z(self) -> float:
        return self.floor_z + self.height

    @property
    def shape(self) -> Polygon:
        return Polygon(self.polygon)

    def walls(self):
        """List of (p0 (2,), p1 (2,), inward normal (2,)) for each polygon edge, local frame."""
        P = self.polygon
        out = []
        for i in range(len(P)):
            p0, p1 = P[i], P[(i + 1) % len(P)]
            d = (p1 - p0) / np.linalg.norm(p1 - p0)
            out.append((p0, p1, np.array([-d[1], d[0]])))  # CCW polygon: interior on the left
        return out

    def to_world_xy(self, xy: np.ndarray) -> np.ndarray:
        return np.asarray(xy, float) @ self.R[:2, :2].T + self.offset

    def world_polygon(self) -> np.ndarray:
        return self.to_world_xy(self.polygon)


def sample_room(rng: np.random.Generator, room_type: str, shape_rng: np.random.Generator | None = None,
                reshape_p: float = 0.0) -> Room:
    """A random room of ``room_type``: 60% rectangular, 40% L-shaped (a corner cut away). With
    probability ``reshape_p`` (drawn from ``shape_rng``, the hard preset) one corner is chamfered or
    one wall slanted (``reshape``) before the doors and windows are cut."""
    (a0, a1), (b0, b1) = ROOM_SIZES[room_type]
    A, B = rng.uniform(a0, a1), rng.uniform(b0, b1)
    A, B = round(A, 2), round(B, 2)
    if rng.random() < 0.4 and min(A, B) >= 3.2:
        a = round(A * rng.uniform(0.5, 0.72), 2)  # kept part of the top strip
        b = round(B * rng.uniform(0.45, 0.7), 2)
        A, B = A + 0.8, B + 0.6  # L-shapes are a bit larger overall
        poly = np.array([[0, 0], [A, 0], [A, b], [a, b], [a, B], [0, B]], float)
        rects = [(0.0, 0.0, A, b), (0.0, b, a, B)]
    else:
        poly = np.array([[0, 0], [A, 0], [A, B], [0, B]], float)
        rects = [(0.0, 0.0, A, B)]
    if shape_rng is not None and reshape_p > 0 and shape_rng.random() < reshape_p:
        poly, rects = reshape(poly, rects, shape_rng)
    room = Room(room_type, poly, rects, height=float(rng.uniform(2.5, 3.0)), wall_thickness=float(rng.uniform(0.1, 0.25)),
                yaw=float(rng.uniform(-np.pi, np.pi)), offset=rng.uniform(-40, 40, 2), floor_z=float(rng.uniform(-3.0, 6.0)),
                wall_color=WALL_PAINTS[rng.integers(len(WALL_PAINTS))], floor_color=FLOOR_WOODS[rng.integers(len(FLOOR_WOODS))])
    _add_openings(room, rng)
    return room


def reshape(poly: np.ndarray, rects: list, rng) -> tuple[np.ndarray, list]:
    """A non-Manhattan version of a floor plan: a rectangle gets a chamfered corner (45%) or one
    slanted wall (a trapezoid, the wall 12-30 degrees off); an L-shape a chamfered convex corner.
    A chamfer cuts 0.4-1.2 m off both walls of the corner (a 45 degree wall, 60%) or 0.4-1.2 m off
    each independently (another angle). ``rects`` stay the rectangles used for the room's centre
    and ceiling lamps (the floor is then meshed from the polygon)."""
    P = np.asarray(poly, float)
    n = len(P)
    if n == 4 and rng.random() < 0.55:  # trapezoid: move one corner along one of its walls
        k = int(rng.integers(4))
        nb = (k + 1) % 4 if rng.random() < 0.5 else (k - 1) % 4  # the corner slides towards nb
        other = (k - 1) % 4 if nb == (k + 1) % 4 else (k + 1) % 4
        side = np.linalg.norm(P[k] - P[other])  # the wall that gets slanted
        along = np.linalg.norm(P[nb] - P[k])
        dcut = side * np.tan(np.radians(rng.uniform(12.0, 30.0)))
        dcut = min(dcut, along - 2.4)
        if dcut > 0.3:
            Q = P.copy()
            Q[k] = P[k] + (P[nb] - P[k]) / along * dcut
            lo, hi = P.min(0), P.max(0)
            ax = int(np.argmax(np.abs(Q[k] - P[k])))
            if P[k, ax] >= hi[ax] - 1e-9:
                hi[ax] = Q[k, ax]
            else:
                lo[ax] = Q[k, ax]
            return Q, [(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))]
    convex = [i for i in range(n) if np.cross(P[i] - P[i - 1], P[(i + 1) % n] - P[i]) > 0]
    i = int(convex[rng.integers(len(convex))])
    a, b = P[i - 1], P[(i + 1) % n]
    la, lb = np.linalg.norm(P[i] - a), np.linalg.norm(b - P[i])
    c1 = rng.uniform(0.4, 1.2)
    c2 = c1 if rng.random() < 0.6 else rng.uniform(0.4, 1.2)
    c1, c2 = min(c1, la - 1.2), min(c2, lb - 1.2)
    if min(c1, c2) < 0.3:
        return P, rects
    q0 = P[i] + (a - P[i]) / la * c1
    q1 = P[i] + (b - P[i]) / lb * c2
    Q = np.concatenate([P[:i], [q0, q1], P[i + 1:]])
    return np.round(Q, 6), rects


def polygon_triangles(poly: np.ndarray) -> np.ndarray:
    """(T, 3, 2) counter-clockwise triangles covering the simple polygon ``poly`` exactly."""
    tris = shapely.constrained_delaunay_triangles(Polygon(poly))
    out = []
    for g in tris.geoms:
        c = np.asarray(g.exterior.coords)[:3]
        if np.cross(c[1] - c[0], c[2] - c[0]) < 0:
            c = c[::-1]
        out.append(c)
    return np.array(out)


def _polygon_slab(poly, z, color, material, up: bool) -> Mesh:
    T = polygon_triangles(poly)
    if not up:
        T = T[:, ::-1]
    v = np.concatenate([T.reshape(-1, 2), np.full((T.size // 2, 1), z)], 1)
    return _colored(v, np.arange(len(v), dtype=np.int32).reshape(-1, 3), color, material)


def open_doorways(room: Room, rng, p: float, textures: bool = False) -> None:
    """Each door, with probability ``p``, loses its leaf and opens onto a neighbouring room behind
    its wall: a floor at the same height as the room's (continuing under the doorway), a ceiling,
    three walls and, 70% of the time, one piece of furniture against its far wall. A neighbour
    must not reach into the room or into another neighbour (else the door keeps its leaf)."""
    th, H = room.wall_thickness, room.height
    walls = room.walls()
    taken = []
    for oi, o in enumerate(room.openings):
        if o.kind != "door" or rng.random() >= p:
            continue
        p0, p1, nin = walls[o.wall]
        d = (p1 - p0) / np.linalg.norm(p1 - p0)
        out = -nin
        lo, hi, D = o.s0 - rng.uniform(0.4, 2.2), o.s1 + rng.uniform(0.4, 2.2), rng.uniform(2.0, 4.0)
        for _ in range(3):
            def pt(s, e):
                return p0 + d * s + out * e
            inner = Polygon([pt(lo, th), pt(hi, th), pt(hi, th + D), pt(lo, th + D)])
            shell = inner.buffer(th * 0.9, join_style="mitre")
            if not shell.intersects(room.shape) and not any(shell.intersects(t) for t in taken):
                break
            lo, hi, D = (lo + o.s0) / 2, (hi + o.s1) / 2, D * 0.7
        else:
            continue
        taken.append(shell)
        o.leaf = False
        fc = (FLOOR_STONES if textures and rng.random() < 0.4 else FLOOR_WOODS)
        fcol = fc[rng.integers(len(fc))]
        fmat = MAT_TILES if fc is FLOOR_STONES else MAT_PLANKS
        wcol = WALL_PAINTS[rng.integers(len(WALL_PAINTS))]
        yaw = float(np.arctan2(d[1], d[0]))
        parts = [quad((*pt(lo, 0), 0), (*pt(lo, th + D), 0), (*pt(hi, th + D), 0), (*pt(hi, 0), 0), fcol, fmat),
                 quad((*pt(lo, th), H), (*pt(hi, th), H), (*pt(hi, th + D), H), (*pt(lo, th + D), H), (246, 246, 244))]
        for (s0, s1, e0, e1) in ((lo - th, hi + th, th + D, th + D + th), (lo - th, lo, th, th + D), (hi, hi + th, th, th + D)):
            c = pt((s0 + s1) / 2, (e0 + e1) / 2)
            parts.append(box((c[0], c[1], H / 2), (s1 - s0, e1 - e0, H + 0.04), wcol, yaw=yaw))
        # the polygon's winding follows the wall direction; make it counter-clockwise
        poly = np.asarray(inner.exterior.coords)[:4]
        if Polygon(poly).exterior.is_ccw is False:
            poly = poly[::-1]
        if rng.random() < 0.7:
            cat = ("cabinet", "bookshelf", "dresser", "wardrobe", "sofa", "armchair", "tv_stand")[int(rng.integers(7))]
            m = fm.build(cat, rng)
            sx, sy, _ = m.bounds[1] - m.bounds[0]
            if hi - lo > sy + 0.1 and D > sx + 0.3:
                sc = rng.uniform(lo + sy / 2 + 0.05, hi - sy / 2 - 0.05)
                c = pt(sc, th + D - sx / 2 - 0.03)
                fy = float(np.arctan2(nin[1], nin[0]))  # facing the doorway
                R = np.array([[np.cos(fy), -np.sin(fy), 0], [np.sin(fy), np.cos(fy), 0], [0, 0, 1.0]])
                parts.append(m.transformed(R, np.array([c[0], c[1], 0.0])))
        room.neighbours.append(Neighbour(oi, poly, 0.0, concat(parts)))


def _add_openings(room: Room, rng) -> None:
    walls = room.walls()
    lengths = np.array([np.linalg.norm(p1 - p0) for p0, p1, _ in walls])
    order = rng.permutation(len(walls))
    taken: dict[int, list] = {}

    def fits(w, s0, s1):
        return all(s1 + 0.3 < a or s0 - 0.3 > b for a, b in taken.get(w, []))

    def add(kind, width, z0, z1, tries=20):
        for _ in range(tries):
            w = int(order[rng.integers(len(order))])
            L = lengths[w]
            if L < width + 0.8:
                continue
            s0 = rng.uniform(0.4, L - 0.4 - width)
            if fits(w, s0, s0 + width):
                taken.setdefault(w, []).append((s0, s0 + width))
                room.openings.append(Opening(w, kind, float(s0), float(s0 + width), float(z0), float(z1)))
                return True
        return False

    add("door", rng.uniform(0.8, 0.95), 0.0, rng.uniform(2.0, min(2.15, room.height - 0.25)))
    if rng.random() < 0.25:
        add("door", rng.uniform(0.8, 0.95), 0.0, rng.uniform(2.0, min(2.15, room.height - 0.25)))
    for _ in range(int(rng.integers(0, 3))):
        sill = rng.uniform(0.8, 1.0)
        add("window", rng.uniform(0.8, 1.8), sill, min(room.height - 0.25, sill + rng.uniform(1.0, 1.4)))


def room_mesh(room: Room) -> Mesh:
    """The room's structure (floor, ceiling, walls with openings, door leaves, window panes), local frame."""
    th, H = room.wall_thickness, room.height
    parts = []
    if abs(sum((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in room.rects) - room.shape.area) < 1e-6:
        for x0, y0, x1, y1 in room.rects:
            parts.append(quad((x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0), room.floor_color, room.floor_material))
            parts.append(quad((x0, y0, H), (x0, y1, H), (x1, y1, H), (x1, y0, H), (246, 246, 244)))
    else:  # a chamfered or slanted room: floor and ceiling triangulated from the polygon
        parts.append(_polygon_slab(room.polygon, 0.0, room.floor_color, room.floor_material, up=True))
        parts.append(_polygon_slab(room.polygon, H, (246, 246, 244), MAT_PLAIN, up=False))
    walls = room.walls()
    n = len(walls)
    for i, (p0, p1, nin) in enumerate(walls):
        L = float(np.linalg.norm(p1 - p0))
        d = (p1 - p0) / L
        # extend past convex corners so the outer corner is closed (reflex corners need no extension)
        prev_d = walls[(i - 1) % n][1] - walls[(i - 1) % n][0]
        next_d = walls[(i + 1) % n][1] - walls[(i + 1) % n][0]
        convex_start = np.cross(prev_d, d) > 0
        convex_end = np.cross(d, next_d) > 0
        e0 = th if convex_start else 0.0
        e1 = th if convex_end else 0.0
        ops = sorted([o for o in room.openings if o.wall == i], key=lambda o: o.s0)
        pieces = []  # (s0, s1, z0, z1) in along-wall coordinates
        s = -e0
        for o in ops:
            pieces.append((s, o.s0, -0.02, H + 0.02))
            if o.z0 > 0:
                pieces.append((o.s0, o.s1, -0.02, o.z0))
            pieces.append((o.s0, o.s1, o.z1, H + 0.02))
            s = o.s1
        pieces.append((s, L + e1, -0.02, H + 0.02))
        yaw = float(np.arctan2(d[1], d[0]))
        for s0, s1, z0, z1 in pieces:
            if s1 - s0 < 1e-6 or z1 - z0 < 1e-6:
                continue
            c = p0 + d * (s0 + s1) / 2 - nin * th / 2
            parts.append(box((c[0], c[1], (z0 + z1) / 2), (s1 - s0, th, z1 - z0), room.wall_color, yaw=yaw, material=room.wall_material))
        for o in ops:  # closed door leaf at the outer face, glass pane in the middle of the wall
            if not o.leaf:
                continue
            depth_in = th - 0.02 if o.kind == "door" else th / 2
            c = p0 + d * (o.s0 + o.s1) / 2 - nin * depth_in
            color = (130, 95, 65) if o.kind == "door" else (175, 205, 225)
            mat = MAT_PLAIN if o.kind == "door" else MAT_GLASS
            parts.append(box((c[0], c[1], (o.z0 + o.z1) / 2), (o.s1 - o.s0, 0.03, o.z1 - o.z0), color, yaw=yaw, material=mat))
    parts += [nb.mesh for nb in room.neighbours]
    return concat(parts)
