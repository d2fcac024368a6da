"""Furniture layout rules in the room's local frame (like real homes and 3D-FRONT).

Wall-backed items stand with their back against a wall, facing into the room; relational groups
(bed + nightstands, sofa + coffee table facing a TV stand, dining table + chairs, desk + chair,
pendant over the table); clear zones in front of doors, in front of windows for tall items and in
front of each item (walking clearance). Mostly axis-aligned, a minority of free orientations.
Every accepted item's oriented box is disjoint from every other's (3D box test) and inside the
room, so the layout has no interpenetration by construction (meshes lie inside their boxes).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon, box as sbox
from shapely import affinity
from shapely.prepared import prep

from . import furniture_models as fm
from .mesh import Mesh
from .rooms import Room

GAP = 0.01  # minimum clearance between any two boxes, metres
# walking-clearance depth kept free in front of each item (items of its own group may use it)
FRONT_CLEARANCE = {"bed": 0.5, "wardrobe": 0.6, "dresser": 0.5, "bookshelf": 0.45, "cabinet": 0.45, "tv_stand": 0.6,
                   "sofa": 0.45, "desk": 0.5, "nightstand": 0.0, "armchair": 0.3}


@dataclass
class Item:
    category: str
    mesh: Mesh          # object frame
    x: float            # local xy of the object origin (bottom centre)
    y: float
    z: float            # local z of the object origin (0 on the floor; ceiling - height for pendants)
    yaw: float          # local yaw (front direction)
    group: int
    free: bool = False  # a free (not wall/group-aligned) orientation
    # radians: half-width of the uniform yaw noise that nothing else in the scene reveals (a chair's
    # jitter at its table; pi: any yaw); 0 where walls, a parent or the group fix the yaw. Recorded
    # only (no random draw depends on it): ``bench/yaw_ceiling.py`` reads it
    spread: float = 0.0

    @property
    def size(self) -> np.ndarray:
        lo, hi = self.mesh.bounds
        return hi - lo

    def footprint(self, pad: float = 0.0) -> Polygon:
        sx, sy, _ = self.size
        p = sbox(-sx / 2 - pad, -sy / 2 - pad, sx / 2 + pad, sy / 2 + pad)
        return affinity.translate(affinity.rotate(p, self.yaw, origin=(0, 0), use_radians=True), self.x, self.y)

    def front_zone(self, depth: float) -> Polygon:
        sx, sy, _ = self.size
        p = sbox(sx / 2, -sy / 2, sx / 2 + depth, sy / 2)
        return affinity.translate(affinity.rotate(p, self.yaw, origin=(0, 0), use_radians=True), self.x, self.y)


class Layout:
    """Accumulates items, checking every new one against the room, the others and the keep-out zones."""

    def __init__(self, room: Room, rng: np.random.Generator, angled: bool = False):
        self.room, self.rng = room, rng
        self.angled = angled  # the hard preset: more items off the room axes (see ``furnish``)
        self.items: list[Item] = []
        self.inner = prep(room.shape.buffer(-GAP))
        self.zones: list[tuple[Polygon, float, int]] = []  # (polygon, max height allowed inside, exempt group)
        self._group = 0
        for p0, p1, nin, o in self._openings():
            d = (p1 - p0) / np.linalg.norm(p1 - p0)
            depth = 0.9 if o.kind == "door" else 0.35
            a, b = p0 + d * (o.s0 - (0.1 if o.kind == "door" else 0.0)), p0 + d * (o.s1 + (0.1 if o.kind == "door" else 0.0))
            poly = Polygon([a, b, b + nin * depth, a + nin * depth])
            self.zones.append((poly, 0.0 if o.kind == "door" else o.z0 - 0.02, -1))

    def _openings(self):
        walls = self.room.walls()
        for o in self.room.openings:
            p0, p1, nin = walls[o.wall]
            yield p0, p1, nin, o

    def new_group(self) -> int:
        self._group += 1
        return self._group

    def ok(self, it: Item) -> bool:
        fp = it.footprint()
        if it.z < 0 or it.z + it.size[2] > self.room.height + 1e-9:
            return False
        if not self.inner.contains(fp):
            return False
        z0, z1 = it.z, it.z + it.size[2]
        fpg = it.footprint(GAP)
        for o in self.items:
            if o.z < z1 + GAP and z0 < o.z + o.size[2] + GAP and fpg.intersects(o.footprint()):
                return False
        for poly, hmax, exempt in self.zones:
            if exempt != it.group and z1 > hmax and fp.intersects(poly):
                return False
        return True

    def add(self, it: Item) -> bool:
        if not self.ok(it):
            return False
        # the new item's own front clearance must not already be blocked by another group's item
        c = FRONT_CLEARANCE.get(it.category, 0.0)
        if c > 0:
            zone = it.front_zone(c)
            if any(o.group != it.group and o.z < 0.5 * self.room.height and zone.intersects(o.footprint()) for o in self.items):
                return False
            self.zones.append((zone, 0.0, it.group))
        self.items.append(it)
        return True

    # -- placement helpers
    def against_wall(self, category: str, mesh: Mesh, group: int, tries: int = 30, wall: int | None = None, s: float | None = None):
        """Put ``mesh`` with its back (-x) against a wall, facing into the room. Returns the Item or None."""
        walls = self.room.walls()
        lengths = np.array([np.linalg.norm(p1 - p0) for p0, p1, _ in walls])
        sx, sy, _ = mesh.bounds[1] - mesh.bounds[0]
        for _ in range(tries):
            w = wall if wall is not None else int(self.rng.choice(len(walls), p=lengths / lengths.sum()))
            p0, p1, nin = walls[w]
            L = lengths[w]
            if L < sy + 2 * GAP:
                continue
            ss = s if s is not None else self.rng.uniform(sy / 2 + GAP, L - sy / 2 - GAP)
            d = (p1 - p0) / L
            c = p0 + d * ss + nin * (sx / 2 + self.rng.uniform(0.015, 0.04))
            it = Item(category, mesh, float(c[0]), float(c[1]), 0.0, float(np.arctan2(nin[1], nin[0])), group)
            if self.add(it):
                return it
            if s is not None:
                break
        return None

    def relative(self, parent: Item, category: str, mesh: Mesh, dx: float, dy: float, dyaw: float, group: int, free=False,
                 spread: float = 0.0):
        """Place ``mesh`` at (dx, dy) in ``parent``'s frame, yawed by parent.yaw + dyaw."""
        c, s = np.cos(parent.yaw), np.sin(parent.yaw)
        it = Item(category, mesh, parent.x + c * dx - s * dy, parent.y + s * dx + c * dy, 0.0, parent.yaw + dyaw, group, free,
                  spread)
        return it if self.add(it) else None

    def free_standing(self, category: str, mesh: Mesh, group: int, yaw: float | None = None, tries: int = 30, margin: float = 0.3):
        x0, y0, x1, y1 = self.room.shape.bounds
        for _ in range(tries):
            x, y = self.rng.uniform(x0 + margin, x1 - margin), self.rng.uniform(y0 + margin, y1 - margin)
            free = yaw is None
            a = self.rng.uniform(-np.pi, np.pi) if free else yaw
            it = Item(category, mesh, float(x), float(y), 0.0, float(a), group, free, np.pi if free else 0.0)
            if self.add(it):
                return it
        return None

    def in_corner(self, category: str, mesh: Mesh, group: int, tries: int = 6):
        """Put ``mesh`` diagonally across a convex corner of the room, its back to the corner, facing
        along the corner's bisector (45 degrees off both walls of a right-angled corner)."""
        P = self.room.polygon
        n = len(P)
        convex = [i for i in range(n) if np.cross(P[i] - P[i - 1], P[(i + 1) % n] - P[i]) > 0]
        sx, sy, _ = mesh.bounds[1] - mesh.bounds[0]
        for _ in range(tries):
            i = int(convex[self.rng.integers(len(convex))])
            a = (P[i - 1] - P[i]) / np.linalg.norm(P[i - 1] - P[i])
            b = (P[(i + 1) % n] - P[i]) / np.linalg.norm(P[(i + 1) % n] - P[i])
            bis = (a + b) / np.linalg.norm(a + b)
            half = np.arccos(np.clip(np.dot(a, bis), -1, 1))  # half the corner's interior angle
            t = sy / 2 / np.tan(half) + 0.03 + sx / 2
            c = P[i] + bis * t
            it = Item(category, mesh, float(c[0]), float(c[1]), 0.0, float(np.arctan2(bis[1], bis[0])), group, True)
            if self.add(it):
                return it
        return None

    def pendant(self, mesh: Mesh, x: float, y: float, group: int):
        h = mesh.bounds[1, 2] - mesh.bounds[0, 2]
        it = Item("ceiling_lamp", mesh, float(x), float(y), float(self.room.height - h), 0.0, group)
        return it if self.add(it) else None


def _jitter(rng, p_free: float, amp: float):
    """A small yaw perturbation with probability p_free (free orientation), else 0: (yaw, free, spread)."""
    return (float(rng.uniform(-amp, amp)), True, amp) if rng.random() < p_free else (0.0, False, 0.0)


def _seat_around(L: Layout, table: Item, chair_cat: str, rng, g):
    sx, sy, _ = table.size
    style = int(rng.integers(1 << 30))
    n_side = max(1, int((sy - 0.1) // 0.6))
    for side in (1, -1):
        for k in range(n_side):
            m = fm.build(chair_cat, np.random.default_rng(style))  # matching chairs
            cs = m.bounds[1] - m.bounds[0]
            dy = (k - (n_side - 1) / 2) * (sy / n_side)
            j, free, sp = _jitter(rng, 0.8, 0.45) if L.angled else _jitter(rng, 0.25, 0.3)  # angled: chairs pulled out and turned
            L.relative(table, chair_cat, m, side * (sx / 2 + cs[0] / 2 + rng.uniform(0.06, 0.18)), dy,
                       (np.pi if side > 0 else 0.0) + j, g, free, sp)
    if sy > 1.5 or rng.random() < 0.5:
        for side in (1, -1):
            if rng.random() < 0.6:
                m = fm.build(chair_cat, np.random.default_rng(style))
                cs = m.bounds[1] - m.bounds[0]
                j, free, sp = _jitter(rng, 0.6, 0.4) if L.angled else (0.0, False, 0.0)
                L.relative(table, chair_cat, m, 0.0, side * (sy / 2 + cs[0] / 2 + rng.uniform(0.06, 0.18)), -side * np.pi / 2 + j, g,
                           free, sp)


def _seat_round(L: Layout, table: Item, rng, g):
    R = table.size[0] / 2
    n = int(rng.integers(2, 5))
    a0 = rng.uniform(0, 2 * np.pi)
    style = int(rng.integers(1 << 30))
    for k in range(n):
        m = fm.build("chair", np.random.default_rng(style))
        cs = m.bounds[1] - m.bounds[0]
        a = a0 + 2 * np.pi * k / n
        r = R + cs[0] / 2 + rng.uniform(0.05, 0.15)
        L.relative(table, "chair", m, r * np.cos(a), r * np.sin(a), a + np.pi, g, free=True)


def _room_center(L: Layout):
    rects = L.room.rects
    x0, y0, x1, y1 = max(rects, key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
    return (x0 + x1) / 2, (y0 + y1) / 2, (x0, y0, x1, y1)


def _dining_group(L: Layout, rng, round_table: bool | None = None):
    g = L.new_group()
    cx, cy, (x0, y0, x1, y1) = _room_center(L)
    rnd = rng.random() < 0.35 if round_table is None else round_table
    cat = "round_table" if rnd else "dining_table"
    for _ in range(20):
        m = fm.build(cat, rng)
        yaw = 0.0 if (x1 - x0) < (y1 - y0) else np.pi / 2  # long side along the long room axis
        if rng.random() < (0.3 if L.angled else 0.1):
            yaw = float(rng.uniform(-np.pi, np.pi))
        it = Item(cat, m, cx + rng.uniform(-0.4, 0.4), cy + rng.uniform(-0.4, 0.4), 0.0, yaw, g)
        if L.add(it):
            (_seat_round(L, it, rng, g) if rnd else _seat_around(L, it, "chair", rng, g))
            if rng.random() < 0.8:
                L.pendant(fm.build("ceiling_lamp", rng), it.x, it.y, g)
            return it
    return None


def _bed_group(L: Layout, rng):
    g = L.new_group()
    bed = L.against_wall("bed", fm.build("bed", rng), g, tries=80)
    if bed is None:
        return None
    n = int(rng.choice([0, 1, 2, 2, 2]))
    sides = [1, -1] if n == 2 else ([int(rng.choice([1, -1]))] if n == 1 else [])
    style = int(rng.integers(1 << 30))
    for s in sides:
        m = fm.build("nightstand", np.random.default_rng(style))
        ns = m.bounds[1] - m.bounds[0]
        L.relative(bed, "nightstand", m, -bed.size[0] / 2 + ns[0] / 2 + 0.01, s * (bed.size[1] / 2 + ns[1] / 2 + rng.uniform(0.03, 0.12)), 0.0, g)
    return bed


def _wall_hit(L: Layout, x, y, yaw):
    """First wall hit by the ray from (x, y) along yaw: (wall index, along-wall s) or None."""
    o, d = np.array([x, y]), np.array([np.cos(yaw), np.sin(yaw)])
    best = None
    for i, (p0, p1, nin) in enumerate(L.room.walls()):
        e = p1 - p0
        A = np.array([d, -e]).T
        if abs(np.linalg.det(A)) < 1e-9:
            continue
        t, u = np.linalg.solve(A, p0 - o)
        if t > 0 and 0 <= u <= 1 and (best is None or t < best[0]):
            best = (t, i, u * np.linalg.norm(e), nin)
    return best


def _sofa_group(L: Layout, rng):
    g = L.new_group()
    sofa = L.against_wall("sofa", fm.build("sofa", rng), g, tries=60) if rng.random() < (0.6 if L.angled else 0.85) else None
    if sofa is None:
        cx, cy, _ = _room_center(L)
        for _ in range(15):
            m = fm.build("sofa", rng)
            x, y = cx + rng.uniform(-1, 1), cy + rng.uniform(-1, 1)
            a, free = float(rng.choice([0, np.pi / 2, np.pi, -np.pi / 2])), False
            if L.angled and rng.random() < 0.7:  # angled: a free-standing seating group turned off the room axes
                a, free = a + float(rng.uniform(-0.7, 0.7)), True
            it = Item("sofa", m, x, y, 0.0, a, g, free)
            if L.add(it):
                sofa = it
                break
    if sofa is None:
        return None
    table = None
    if rng.random() < 0.9:
        m = fm.build("coffee_table", rng)
        table = L.relative(sofa, "coffee_table", m, sofa.size[0] / 2 + (m.bounds[1, 0] - m.bounds[0, 0]) / 2 + rng.uniform(0.3, 0.5), 0.0, 0.0, g)
    if rng.random() < 0.85:  # TV stand on the opposite wall, facing the sofa
        hit = _wall_hit(L, sofa.x, sofa.y, sofa.yaw)
        m = fm.build("tv_stand", rng)
        ok = None
        if hit is not None and np.dot(hit[3], [np.cos(sofa.yaw), np.sin(sofa.yaw)]) < -0.99:
            ok = L.against_wall("tv_stand", m, g, wall=hit[1], s=hit[2])
        if ok is None and hit is not None:
            dist = min(hit[0] - 0.3, rng.uniform(2.2, 3.2))
            L.relative(sofa, "tv_stand", m, dist, 0.0, np.pi, g)
    if table is not None:
        for s in (1, -1):
            if rng.random() < 0.4:
                m = fm.build("armchair", rng)
                a = m.bounds[1] - m.bounds[0]
                j, free, sp = _jitter(rng, 0.85, 0.7) if L.angled else _jitter(rng, 0.35, 0.45)
                dx = sofa.size[0] / 2 + 0.4 + table.size[0] / 2
                L.relative(sofa, "armchair", m, dx, s * (table.size[1] / 2 + a[0] / 2 + rng.uniform(0.3, 0.5)), -s * np.pi / 2 + j, g,
                           free, sp)
    return sofa


def _desk_group(L: Layout, rng):
    g = L.new_group()
    desk = L.against_wall("desk", fm.build("desk", rng), g, tries=60)
    if desk is None:
        return None
    cat = "office_chair" if rng.random() < 0.6 else "chair"
    m = fm.build(cat, rng)
    c = m.bounds[1] - m.bounds[0]
    j, free, sp = _jitter(rng, 0.85, 0.8) if L.angled else _jitter(rng, 0.4, 0.5)
    L.relative(desk, cat, m, desk.size[0] / 2 + c[0] / 2 + rng.uniform(0.08, 0.3), rng.uniform(-0.15, 0.15), np.pi + j, g, free,
               sp)
    return desk


CORNER_P = {"armchair": 0.35, "chair": 0.3, "tv_stand": 0.3, "cabinet": 0.15, "dresser": 0.1}  # angled: diagonal across a corner


def _single(L: Layout, cat: str, rng, free_p: float = 0.0):
    g = L.new_group()
    m = fm.build(cat, rng)
    if L.angled and rng.random() < CORNER_P.get(cat, 0.0):
        it = L.in_corner(cat, m, g)
        if it is not None:
            return it
    if L.angled and cat in ("armchair", "chair"):
        free_p = max(free_p, 0.7)
    if rng.random() < free_p:
        return L.free_standing(cat, m, g)
    return L.against_wall(cat, m, g)


def _ceiling_lamps(L: Layout, rng, n: int):
    for x0, y0, x1, y1 in L.room.rects[:n]:
        L.pendant(fm.build("ceiling_lamp", rng), (x0 + x1) / 2 + rng.uniform(-0.3, 0.3), (y0 + y1) / 2 + rng.uniform(-0.3, 0.3), L.new_group())


def furnish(room: Room, rng: np.random.Generator, angled: bool = False) -> Layout:
    """Furnish ``room`` according to its room type. Returns the Layout (items in the local frame).

    ``angled`` (the hard preset) turns more items off the room axes: dining chairs pulled out and
    turned (70%, up to 26 degrees), armchairs angled towards the coffee table (85%, up to 40), desk
    chairs rotated (85%, up to 46), 30% of dining tables and most free-standing sofa groups at a
    free yaw, and armchairs, TV stands, cabinets and dressers sometimes diagonal across a corner.
    Off: the f3d-v1 layouts, draw for draw."""
    L = Layout(room, rng, angled)
    t = room.room_type
    P = rng.random
    if t == "bedroom":
        _bed_group(L, rng)
        if P() < 0.8: _single(L, "wardrobe", rng)
        if P() < 0.5: _single(L, "dresser", rng)
        if P() < 0.3: _desk_group(L, rng)
        if P() < 0.3: _single(L, "armchair", rng, free_p=0.5)
        if P() < 0.25: _single(L, "bookshelf", rng)
        if P() < 0.2: _single(L, "cabinet", rng)
        if P() < 0.2: _single(L, "tv_stand", rng)
        if P() < 0.25: _single(L, "floor_lamp", rng, free_p=0.3)
    elif t == "living_room":
        _sofa_group(L, rng)
        if P() < 0.5: _single(L, "bookshelf", rng)
        if P() < 0.5: _single(L, "cabinet", rng)
        if P() < 0.3: _single(L, "armchair", rng, free_p=0.6)
        if P() < 0.5: _single(L, "floor_lamp", rng, free_p=0.3)
        if P() < 0.2: _dining_group(L, rng, round_table=True)
        if P() < 0.2: _single(L, "dresser", rng)
    elif t == "dining_room":
        _dining_group(L, rng)
        if P() < 0.6: _single(L, "cabinet", rng)
        if P() < 0.3: _single(L, "bookshelf", rng)
        if P() < 0.3: _single(L, "dresser", rng)
        if P() < 0.2: _single(L, "armchair", rng, free_p=0.5)
        if P() < 0.2: _single(L, "floor_lamp", rng)
    else:  # study
        _desk_group(L, rng)
        for _ in range(int(rng.integers(1, 3))): _single(L, "bookshelf", rng)
        if P() < 0.5: _single(L, "cabinet", rng)
        if P() < 0.5: _single(L, "armchair", rng, free_p=0.5)
        if P() < 0.4: _single(L, "floor_lamp", rng, free_p=0.3)
        if P() < 0.2: _single(L, "sofa", rng)
        if P() < 0.2: _single(L, "wardrobe", rng)
    if angled:  # an occasional chair or armchair standing free at an angle, or across a corner
        for _ in range(int(rng.integers(0, 2))):  # 0-1: more would make a third of the targets chairs
            _single(L, "chair" if P() < 0.5 else "armchair", rng, free_p=0.7)
    if not any(it.category == "ceiling_lamp" for it in L.items) or P() < 0.3:
        if P() < 0.9:
            _ceiling_lamps(L, rng, 1 if len(room.rects) == 1 or P() < 0.5 else 2)
    return L
