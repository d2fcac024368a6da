"""Procedural rooms: rectangular and L-shaped floor plans with thick walls, floor, ceiling, doors
and windows, placed in the world with an arbitrary yaw, xy offset and floor height.

Everything is built in the room's local frame (x, y along the walls, z = 0 on the floor) and moved
to the world by ``Room.R`` / ``Room.t``: world = R @ local + t. Units: metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon

from .mesh import MAT_GLASS, MAT_PLANKS, MAT_PLAIN, Mesh, box, concat, quad

ROOM_TYPES = ("bedroom", "living_room", "dining_room", "study")
# (min, max) of the bounding rectangle's sides, metres
ROOM_SIZES = {"bedroom": ((3.0, 5.0), (3.0, 5.5)), "living_room": ((4.0, 7.0), (3.6, 6.0)),
              "dining_room": ((3.4, 5.5), (3.2, 5.0)), "study": ((2.8, 4.5), (2.8, 4.2))}
WALL_PAINTS = np.array([[236, 232, 222], [222, 228, 232], [214, 200, 180], [200, 212, 196], [238, 224, 214], [190, 196, 206]])
FLOOR_WOODS = np.array([[168, 128, 88], [196, 160, 118], [120, 88, 60], [150, 150, 146], [210, 190, 160]])


@dataclass
class Opening:
    """A hole in wall ``wall``: along-wall interval [s0, s1] and height interval [z0, z1] (local)."""

    wall: int
    kind: str  # "door" | "window"
    s0: float
    s1: float
    z0: float
    z1: float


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


def sample_room(rng: np.random.Generator, room_type: str) -> Room:
    """A random room of ``room_type``: 60% rectangular, 40% L-shaped (a corner cut away)."""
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
    room = Room(room_type, poly, rects, height=float(rng.uniform(2.5, 3.0)), wall_thickness=float(rng.uniform(0.1, 0.25)),
                yaw=float(rng.uniform(-np.pi, np.pi)), offset=rng.uniform(-40, 40, 2), floor_z=float(rng.uniform(-3.0, 6.0)),
                wall_color=WALL_PAINTS[rng.integers(len(WALL_PAINTS))], floor_color=FLOOR_WOODS[rng.integers(len(FLOOR_WOODS))])
    _add_openings(room, rng)
    return room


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
    for x0, y0, x1, y1 in room.rects:
        parts.append(quad((x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0), room.floor_color, MAT_PLANKS))
        parts.append(quad((x0, y0, H), (x0, y1, H), (x1, y1, H), (x1, y0, H), (246, 246, 244)))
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
            parts.append(box((c[0], c[1], (z0 + z1) / 2), (s1 - s0, th, z1 - z0), room.wall_color, yaw=yaw))
        for o in ops:  # closed door leaf at the outer face, glass pane in the middle of the wall
            depth_in = th - 0.02 if o.kind == "door" else th / 2
            c = p0 + d * (o.s0 + o.s1) / 2 - nin * depth_in
            color = (130, 95, 65) if o.kind == "door" else (175, 205, 225)
            mat = MAT_PLAIN if o.kind == "door" else MAT_GLASS
            parts.append(box((c[0], c[1], (o.z0 + o.z1) / 2), (o.s1 - o.s0, 0.03, o.z1 - o.z0), color, yaw=yaw, material=mat))
    return concat(parts)
