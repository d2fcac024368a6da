"""Clutter for the hard preset: small things on the floor, on furniture tops and on bookshelf boards,
rugs, potted plants and wall-mounted items (shelves with things on them, flat TVs, pictures).

Clutter is scene structure for the placer (points it must not collide with) but never a target,
and it never touches the volume of an item that could be the target:
- floor clutter, plants and rugs keep ``FLOOR_MARGIN`` off every furniture footprint whose height
  range they share (rugs: ``RUG_MARGIN``), off the door clearance zones, inside the room;
- wall items keep ``GAP`` off every furniture box in 3D (a picture above a sofa is fine);
- things on a top stand on an item's top face; ``build_scene`` then never picks that item as a
  target (``Clutter.on``), so every target still stands free;
- things on bookshelf boards become part of the bookshelf's own mesh (inside its box, like its books).
Everything is in the room's local frame and drawn from the generator's own clutter stream.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely import affinity
from shapely.geometry import Point, Polygon, box as sbox
from shapely.prepared import prep

from . import furniture_models as fm
from .layout import GAP, Layout
from .mesh import MAT_FABRIC, MAT_PLAIN, MAT_RUG, Mesh, box, box_minmax, concat, cylinder

FLOOR_MARGIN = 0.08  # floor clutter and plants: clearance to furniture footprints, metres
RUG_MARGIN = 0.03
TOPS = ("dining_table", "desk", "dresser", "nightstand", "tv_stand", "coffee_table", "cabinet", "round_table")
CERAMICS = np.array([[230, 225, 215], [60, 90, 130], [170, 80, 60], [200, 190, 120], [90, 120, 90], [40, 40, 45], [240, 240, 240]])
LEAVES = np.array([[60, 110, 50], [40, 90, 45], [90, 130, 60], [50, 80, 40]])


@dataclass
class Clutter:
    kind: str           # floor, plant, rug, top, wall
    mesh: Mesh          # room-local frame, posed
    x: float            # local xy of the box centre, z of its bottom
    y: float
    z: float
    size: np.ndarray    # (3,) box extents along its yaw
    yaw: float
    on: int | None = None  # the furniture item it stands on (kind "top")

    def footprint(self, pad: float = 0.0) -> Polygon:
        sx, sy, _ = self.size
        p = sbox(-sx / 2 - pad, -sy / 2 - pad, sx / 2 + pad, sy / 2 + pad)
        return affinity.translate(affinity.rotate(p, self.yaw, origin=(0, 0), use_radians=True), self.x, self.y)


def _u(rng, a, b):
    return float(rng.uniform(a, b))


def _pose(parts, x, y, z, yaw) -> Mesh:
    m = concat(parts)
    c, s = np.cos(yaw), np.sin(yaw)
    return m.transformed(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.array([x, y, z]))


# ----------------------------------------------------------------------------- small things (object frame: bottom centre at 0)
def _books(rng, n=None):
    parts, z = [], 0.0
    for _ in range(int(rng.integers(2, 7)) if n is None else n):
        h = _u(rng, 0.02, 0.05)
        parts.append(box((_u(rng, -0.01, 0.01), _u(rng, -0.01, 0.01), z + h / 2), (_u(rng, 0.14, 0.24), _u(rng, 0.18, 0.3), h),
                         fm._pick(rng, fm.FABRICS, 30), yaw=_u(rng, -0.2, 0.2)))
        z += h
    return parts


def _vase(rng):
    r, h = _u(rng, 0.04, 0.09), _u(rng, 0.12, 0.35)
    return [cylinder((0, 0, 0), r, h, fm._pick(rng, CERAMICS), segments=12, radius_top=r * _u(rng, 0.5, 1.1))]


def _bowl(rng):
    r = _u(rng, 0.08, 0.16)
    return [cylinder((0, 0, 0), r * 0.6, _u(rng, 0.05, 0.09), fm._pick(rng, CERAMICS), segments=14, radius_top=r)]


def _table_lamp(rng):
    r, h = _u(rng, 0.08, 0.14), _u(rng, 0.3, 0.5)
    metal, shade = fm._pick(rng, fm.METALS), fm._pick(rng, np.vstack([fm.PAINTS, fm.FABRICS]))
    return [cylinder((0, 0, 0), r * 0.7, 0.03, metal, segments=12), cylinder((0, 0, 0.03), 0.01, h - 0.2, metal, segments=6),
            cylinder((0, 0, h - 0.2), r * 1.3, 0.2, shade, segments=14, radius_top=r * 0.9, material=MAT_FABRIC)]


def _floor_thing(rng):
    k = int(rng.integers(4))
    if k == 0:  # a cardboard / storage box
        s = (_u(rng, 0.2, 0.5), _u(rng, 0.2, 0.5), _u(rng, 0.12, 0.4))
        col = fm._pick(rng, np.array([[170, 130, 90], [200, 200, 195], [80, 80, 90], [150, 60, 50]]))
        return [box((0, 0, s[2] / 2), s, col)]
    if k == 1:  # a basket
        r = _u(rng, 0.12, 0.25)
        return [cylinder((0, 0, 0), r * 0.85, _u(rng, 0.18, 0.4), fm._pick(rng, fm.WOODS), segments=14, radius_top=r, material=MAT_FABRIC)]
    if k == 2:  # a stack of books
        return _books(rng, int(rng.integers(3, 9)))
    parts = []  # toys: a few blocks and a ball-ish cylinder
    for _ in range(int(rng.integers(2, 5))):
        s = _u(rng, 0.05, 0.14)
        parts.append(box((_u(rng, -0.12, 0.12), _u(rng, -0.12, 0.12), s / 2), (s, s, s), fm._pick(rng, fm.FABRICS, 40), yaw=_u(rng, 0, 1.5)))
    parts.append(cylinder((_u(rng, -0.1, 0.1), _u(rng, -0.1, 0.1), 0), _u(rng, 0.05, 0.1), 0.12, fm._pick(rng, CERAMICS), segments=10))
    return parts


def _plant(rng):
    r, ph = _u(rng, 0.12, 0.24), _u(rng, 0.2, 0.45)
    parts = [cylinder((0, 0, 0), r * 0.75, ph, fm._pick(rng, CERAMICS), segments=14, radius_top=r)]
    h = ph + _u(rng, 0.3, 1.0)
    leaf = fm._pick(rng, LEAVES, 15)
    parts.append(cylinder((0, 0, ph), 0.015, h - ph, (90, 70, 45), segments=6))
    for _ in range(int(rng.integers(4, 9))):  # irregular foliage: boxes and cones at random heights
        z = _u(rng, ph + 0.1, h)
        w = _u(rng, 0.1, 0.3) * (1.2 - 0.5 * (z - ph) / (h - ph + 1e-9))
        c = (_u(rng, -r, r) * 0.8, _u(rng, -r, r) * 0.8)
        if rng.random() < 0.5:
            parts.append(box((c[0], c[1], z), (w, w * _u(rng, 0.3, 1.0), _u(rng, 0.05, 0.2)), fm._pick(rng, LEAVES, 20), yaw=_u(rng, 0, 3.1)))
        else:
            parts.append(cylinder((c[0], c[1], z - 0.1), w / 2, _u(rng, 0.1, 0.3), fm._pick(rng, LEAVES, 20), segments=7, radius_top=0.01))
    return parts


def _rug(rng, sx, sy):
    t = _u(rng, 0.005, 0.015)
    col = fm._pick(rng, np.vstack([fm.FABRICS, [[150, 40, 40], [40, 50, 100], [200, 180, 140]]]), 15)
    return [box((0, 0, t / 2), (sx, sy, t), col, material=MAT_RUG)]


# ----------------------------------------------------------------------------- placement
class _Placer:
    def __init__(self, L: Layout):
        self.L, self.room = L, L.room
        self.inner = prep(self.room.shape.buffer(-0.02))
        self.doors = [p for p, h, g in L.zones if g == -1 and h <= 0.0]
        self.placed: list[Clutter] = []

    def clear_of_furniture(self, c: Clutter, margin: float, skip: int | None = None) -> bool:
        z0, z1 = c.z, c.z + c.size[2]
        fp = c.footprint(margin)
        for k, it in enumerate(self.L.items):
            if k != skip and it.z < z1 + margin and z0 < it.z + it.size[2] + margin and fp.intersects(it.footprint()):
                return False
        return True

    def clear_of_clutter(self, c: Clutter, flat_ok: bool = False) -> bool:
        z0, z1 = c.z, c.z + c.size[2]
        fp = c.footprint(GAP)
        for o in self.placed:
            if flat_ok and (o.kind == "rug" or c.kind == "rug"):
                continue  # a rug lies under other floor clutter
            if o.z < z1 + GAP and z0 < o.z + o.size[2] + GAP and fp.intersects(o.footprint()):
                return False
        return True

    def try_floor(self, c: Clutter, margin: float) -> bool:
        fp = c.footprint()
        if not self.inner.contains(fp) or any(fp.intersects(d) for d in self.doors) and c.kind != "rug":
            return False
        if not self.clear_of_furniture(c, margin) or not self.clear_of_clutter(c, flat_ok=True):
            return False
        self.placed.append(c)
        return True


def _make(kind, parts, x, y, z, yaw, on=None) -> Clutter:
    m = concat(parts)
    lo, hi = m.bounds
    # centre the parts' box on the origin in xy (the object frame's bottom centre)
    sh = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    m = Mesh(m.vertices + sh, m.faces, m.colors, m.materials)
    return Clutter(kind, _pose([m], x, y, z, yaw), float(x), float(y), float(z), hi - lo, float(yaw), on)


def _random_floor_xy(P: _Placer, rng, near_wall: bool, depth: float):
    if near_wall:
        walls = P.room.walls()
        p0, p1, nin = walls[int(rng.integers(len(walls)))]
        L = np.linalg.norm(p1 - p0)
        if L < 0.8:
            return None
        d = (p1 - p0) / L
        c = p0 + d * rng.uniform(0.3, L - 0.3) + nin * (depth / 2 + rng.uniform(0.03, 0.2))
        return c, float(np.arctan2(nin[1], nin[0])) + rng.uniform(-0.3, 0.3)
    x0, y0, x1, y1 = P.room.shape.bounds
    return rng.uniform([x0, y0], [x1, y1]), float(rng.uniform(-np.pi, np.pi))


def _corner_xy(P: _Placer, rng, r):
    Q = P.room.polygon
    n = len(Q)
    i = int(rng.integers(n))
    a = (Q[i - 1] - Q[i]) / np.linalg.norm(Q[i - 1] - Q[i])
    b = (Q[(i + 1) % n] - Q[i]) / np.linalg.norm(Q[(i + 1) % n] - Q[i])
    if np.cross(-a, b) <= 0:  # reflex corner
        return None
    bis = (a + b) / np.linalg.norm(a + b)
    half = np.arccos(np.clip(np.dot(a, bis), -1, 1))
    return Q[i] + bis * (r / np.sin(half) + 0.04)


def _top_rect(it):
    """(half-extents, z) of the usable top face of a furniture item (object frame), or None."""
    sx, sy, sz = it.size
    if it.category == "tv_stand" and sz > 0.7:  # a TV stands on it
        return None
    if it.category == "round_table":
        r = sx / 2 * 0.6
        return (r, r), sz
    return (sx / 2 - 0.05, sy / 2 - 0.05), sz


def _shelf_boxes(mesh: Mesh):
    """(K, 2, 3) min/max corners of the boxes a box-only mesh is made of (8 vertices, 12 faces each)."""
    if len(mesh.vertices) % 8 or mesh.n_faces != 12 * (len(mesh.vertices) // 8):
        return None
    V = mesh.vertices.reshape(-1, 8, 3)
    return np.stack([V.min(1), V.max(1)], 1)


def decorate_bookshelf(it, rng) -> None:
    """Put vases, bowls and boxes into gaps between the books on a bookshelf's boards (part of its mesh)."""
    B = _shelf_boxes(it.mesh)
    if B is None:
        return
    lo, hi = it.mesh.bounds
    W = hi[1] - lo[1]
    ext = B[:, 1] - B[:, 0]
    boards = [b for b in B[3:] if ext_ok(b, W)]
    books = [b for b in B[3:] if not ext_ok(b, W)]
    zs = sorted(b[1, 2] for b in boards)
    parts = []
    for z0, z1 in zip(zs[:-1], zs[1:]):
        if rng.random() > 0.5:
            continue
        row = sorted((b[0, 1], b[1, 1]) for b in books if abs(b[0, 2] - z0) < 1e-6)
        edges = [lo[1] + 0.03] + [v for ab in row for v in ab] + [hi[1] - 0.03]
        gaps = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a > 0.1]
        if not gaps:
            continue
        a, b = gaps[int(rng.integers(len(gaps)))]
        room_h = z1 - z0 - 0.04
        th = _vase(rng) if rng.random() < 0.5 else _bowl(rng)
        m = concat(th)
        ml, mh = m.bounds
        w = max(mh[0] - ml[0], mh[1] - ml[1])
        if w > min(b - a - 0.01, hi[0] - lo[0] - 0.06) or mh[2] > room_h:
            continue
        y = rng.uniform(a + w / 2 + 0.005, b - w / 2 - 0.005)
        parts.append(m.transformed(np.eye(3), np.array([(lo[0] + hi[0]) / 2 + 0.01, y, z0 + 0.001])))
    if parts:
        it.mesh = concat([it.mesh] + parts)


def ext_ok(b, W):
    """A bookshelf board: spans (nearly) the whole inner width and is 2.5 cm thick."""
    e = b[1] - b[0]
    return e[1] > W - 0.06 and abs(e[2] - 0.025) < 1e-6


def add_clutter(L: Layout, rng, density: float = 1.0) -> list[Clutter]:
    """Clutter for the furnished room of ``L`` (see the module doc); returns the placed pieces."""
    P = _Placer(L)
    room = L.room
    # rugs first (largest), then plants, floor things, tops, walls
    if rng.random() < 0.7 * min(1.0, density):
        for _ in range(25):
            sx, sy = rng.uniform(1.0, 3.0), rng.uniform(0.8, 2.2)
            xy, _ = _random_floor_xy(P, rng, False, 0)
            yaw = float(rng.choice([0.0, np.pi / 2])) + (rng.uniform(-0.4, 0.4) if rng.random() < 0.2 else 0.0)
            if P.try_floor(_make("rug", _rug(rng, sx, sy), xy[0], xy[1], 0.0, yaw), RUG_MARGIN):
                break
    for _ in range(int(rng.poisson(1.0 * density))):
        parts = _plant(rng)
        m = concat(parts)
        r = float(np.max(np.abs(m.vertices[:, :2]))) + 0.01
        for _ in range(12):
            if rng.random() < 0.6:
                xy = _corner_xy(P, rng, r)
            else:
                got = _random_floor_xy(P, rng, True, 2 * r)
                xy = None if got is None else got[0]
            if xy is not None and P.try_floor(_make("plant", parts, xy[0], xy[1], 0.0, float(rng.uniform(0, 6.3))), FLOOR_MARGIN):
                break
    for _ in range(int(rng.poisson(3.0 * density))):
        parts = _floor_thing(rng)
        for _ in range(12):
            got = _random_floor_xy(P, rng, rng.random() < 0.5, 0.4)
            if got is not None and P.try_floor(_make("floor", parts, got[0][0], got[0][1], 0.0, got[1]), FLOOR_MARGIN):
                break
    for k, it in enumerate(L.items):
        if it.category == "bookshelf":
            decorate_bookshelf(it, rng)
        if it.category not in TOPS or rng.random() > 0.45 * density:
            continue
        top = _top_rect(it)
        if top is None or min(top[0]) < 0.1:
            continue
        (hx, hy), h = top
        c, s = np.cos(it.yaw), np.sin(it.yaw)
        for _ in range(int(rng.integers(1, 4))):
            kind = int(rng.integers(4))
            parts = (_vase, _bowl, _books, _table_lamp)[kind](rng)
            for _ in range(6):
                dx, dy = rng.uniform(-hx, hx), rng.uniform(-hy, hy)
                x, y = it.x + c * dx - s * dy, it.y + s * dx + c * dy
                cl = _make("top", parts, x, y, it.z + h + 0.001, it.yaw + float(rng.uniform(-0.5, 0.5)), on=k)
                inside = it.footprint(-0.02).contains(cl.footprint())
                if inside and cl.z + cl.size[2] < room.height - 0.05 and P.clear_of_furniture(cl, GAP, skip=k) and P.clear_of_clutter(cl):
                    P.placed.append(cl)
                    break
    walls = room.walls()
    lengths = np.array([np.linalg.norm(p1 - p0) for p0, p1, _ in walls])
    n_wall = int(rng.poisson(1.5 * density))
    for j in range(n_wall):
        kind = ("picture", "picture", "shelf", "tv")[int(rng.integers(4))]
        for _ in range(10):
            w = int(rng.choice(len(walls), p=lengths / lengths.sum()))
            p0, p1, nin = walls[w]
            Lw = lengths[w]
            if kind == "picture":
                W, Hh, D = rng.uniform(0.3, 1.0), rng.uniform(0.3, 0.8), rng.uniform(0.02, 0.035)
                zc = rng.uniform(1.2, 1.8)
                frame = fm._pick(rng, np.vstack([fm.WOODS, fm.METALS, fm.PAINTS]))
                parts = [box((0, 0, Hh / 2), (D, W, Hh), frame),
                         box((D / 2 + 0.002, 0, Hh / 2), (0.004, W - 0.06, Hh - 0.06), fm._pick(rng, np.vstack([fm.FABRICS, CERAMICS]), 40))]
            elif kind == "tv":
                W = rng.uniform(0.8, 1.4)
                Hh, D, zc = W * 9 / 16, rng.uniform(0.04, 0.06), rng.uniform(1.1, 1.5)
                parts = [box((0, 0, Hh / 2), (D, W, Hh), (18, 18, 20)), box((D / 2 + 0.001, 0, Hh / 2), (0.002, W - 0.03, Hh - 0.03), (8, 8, 12))]
            else:
                W, D = rng.uniform(0.6, 1.2), rng.uniform(0.18, 0.26)
                zc = rng.uniform(1.2, 1.8)
                wood = fm._pick(rng, np.vstack([fm.WOODS, fm.PAINTS]))
                parts = [box((0, 0, 0.0125), (D, W, 0.025), wood)]
                y = -W / 2 + 0.03
                while y < W / 2 - 0.12:
                    th = (_vase, _bowl, _books)[int(rng.integers(3))](rng) if rng.random() < 0.7 else []
                    if th:
                        m = concat(th)
                        ml, mh = m.bounds
                        ww = mh[1] - ml[1]
                        if y + ww < W / 2 - 0.02 and mh[0] - ml[0] < D:
                            parts.append(m.transformed(np.eye(3), np.array([-(ml[0] + mh[0]) / 2, y + ww / 2 - (ml[1] + mh[1]) / 2, 0.025])))
                        y += ww + 0.04
                    else:
                        y += 0.1
                Hh = concat(parts).bounds[1, 2]
            if Lw < W + 0.4:
                continue
            sw = rng.uniform(W / 2 + 0.2, Lw - W / 2 - 0.2)
            if any(o.wall == w and sw + W / 2 > o.s0 - 0.15 and sw - W / 2 < o.s1 + 0.15 for o in room.openings):
                continue
            d = (p1 - p0) / Lw
            m = concat(parts)
            dep = m.bounds[1, 0] - m.bounds[0, 0]
            c = p0 + d * sw + nin * (dep / 2 + 0.003)
            z0 = zc - Hh / 2 if kind != "shelf" else zc
            cl = _make("wall", parts, c[0], c[1], z0, float(np.arctan2(nin[1], nin[0])))
            if (cl.z + cl.size[2] < room.height - 0.1 and room.shape.buffer(1e-6).contains(cl.footprint())
                    and P.clear_of_furniture(cl, GAP) and P.clear_of_clutter(cl)):
                P.placed.append(cl)
                break
    return P.placed
