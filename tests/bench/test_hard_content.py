"""The hard preset's scene content (bench/generator: clutter, textures, open doorways, chamfered and
slanted walls, furniture off the room axes), each OFF in f3d-v1 and ON in hard."""
import filecmp
import hashlib
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import MultiPoint, Point, Polygon

from gopi_geo.bench.generator import clutter as cl
from gopi_geo.bench.generator.dataset import views_per_scene, write_scene
from gopi_geo.bench.generator.generate import CLUTTER_ID, GeneratorConfig, build_scene, generate_scene
from gopi_geo.bench.generator.layout import GAP, furnish
from gopi_geo.bench.generator.mesh import MAT_PLAIN, MAT_RUG, MAT_STRIPES, MAT_TILES, MAT_WOOD, quad
from gopi_geo.bench.generator.presets import PRESETS, preset_config
from gopi_geo.bench.generator.render import Renderer
from gopi_geo.bench.generator.rooms import ROOM_TYPES, Room, open_doorways, polygon_triangles, reshape, room_mesh, sample_room
from gopi_geo.categories import symmetry_order
from gopi_geo.types import Camera

HARD = preset_config("hard", width=160, height=120, object_resolution=32)
CONTENT = ("clutter", "textures", "open_door_p", "reshape_p", "angled")


def _wall_angles(poly):
    d = np.diff(np.vstack([poly, poly[:1]]), axis=0)
    a = np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 90.0
    return np.minimum(a, 90.0 - a)  # 0 on a room axis, 45 for a 45-degree wall


def _off_axis(category, local_yaw, deg=5.0):
    if symmetry_order(category) == 0:
        return False
    r = np.degrees(local_yaw) % 90.0
    return min(r, 90.0 - r) > deg


def test_content_options_are_off_in_f3d_v1_and_on_in_hard():
    f3d, hard = PRESETS["f3d-v1"], PRESETS["hard"]
    assert f3d == GeneratorConfig()
    assert all(not getattr(f3d, k) for k in CONTENT)
    assert all(getattr(hard, k) for k in CONTENT)


def test_chamfers_and_slanted_walls():
    rect = np.array([[0, 0], [5.0, 0], [5.0, 4.0], [0, 4.0]])
    kinds = set()
    for i in range(60):
        P, rects = reshape(rect, [(0.0, 0.0, 5.0, 4.0)], np.random.default_rng(i))
        S = Polygon(P)
        assert S.is_valid and S.exterior.is_ccw and S.area < 20.0
        ang = _wall_angles(P)
        if len(P) == 5:  # a chamfer: one new wall, cut 0.4-1.2 m along both old walls
            kinds.add("chamfer45" if abs(ang.max() - 45.0) < 1e-4 else "chamfer")
            cut = 20.0 - S.area  # a right triangle with legs c1, c2
            assert 0.5 * 0.3 ** 2 - 1e-9 <= cut <= 0.5 * 1.2 ** 2 + 1e-9
        else:  # a trapezoid: one wall 12-30 degrees off, the rect inside the polygon
            kinds.add("trapezoid")
            assert len(P) == 4 and 12.0 - 1e-6 <= ang.max() <= 30.0 + 1e-6
            x0, y0, x1, y1 = rects[0]
            assert S.buffer(1e-9).contains(Polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
        T = polygon_triangles(P)  # the floor mesh covers exactly the polygon
        areas = 0.5 * np.abs(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]))
        assert abs(areas.sum() - S.area) < 1e-9 and all(S.buffer(1e-9).contains(Point(t.mean(0))) for t in T)
    assert kinds == {"chamfer45", "chamfer", "trapezoid"}
    # an L-shape gets a chamfered convex corner; its floor and ceiling meshes have the polygon's area
    L = np.array([[0, 0], [6.0, 0], [6.0, 2.5], [3.0, 2.5], [3.0, 5.0], [0, 5.0]])
    P, rects = reshape(L, [(0, 0, 6.0, 2.5), (0, 2.5, 3.0, 5.0)], np.random.default_rng(1))
    room = Room("study", P, rects, 2.6, 0.15, 0.3, np.zeros(2), 0.0, [], np.array([200, 200, 200]), np.array([150, 120, 90]))
    m = room_mesh(room)
    for z, up in ((0.0, 1.0), (2.6, -1.0)):
        F = m.vertices[m.faces]
        flat = np.all(np.abs(F[:, :, 2] - z) < 1e-12, axis=1)
        n = np.cross(F[flat, 1] - F[flat, 0], F[flat, 2] - F[flat, 0])
        assert np.all(n[:, 2] * up > 0) and abs(0.5 * n[:, 2].__abs__().sum() - Polygon(P).area) < 1e-9


def test_reshaped_rooms_are_furnished_inside_with_furniture_against_slanted_walls():
    slanted_backs = reshaped = 0
    for i in range(40):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4], np.random.default_rng([i, 1]), 1.0)
        reshaped += _wall_angles(room.polygon).max() > 11.0
        L = furnish(room, rng, angled=True)
        for it in L.items:
            assert room.shape.contains(it.footprint()), (i, it.category)
        walls = room.walls()
        for it in L.items:  # a wall-backed item facing along a slanted wall's normal is off the room axes
            for p0, p1, nin in walls:
                if symmetry_order(it.category) and _wall_angles(np.array([p0, p1]))[0] > 5 and abs(np.arctan2(nin[1], nin[0]) - it.yaw) < 1e-9:
                    slanted_backs += 1
                    assert _off_axis(it.category, it.yaw)
    assert slanted_backs >= 5 and reshaped >= 36


def test_off_axis_share_and_f3d_v1_layouts_unchanged():
    off = n = 0
    for i in range(200):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4], np.random.default_rng([i, 2]), PRESETS["hard"].reshape_p)
        for it in furnish(room, rng, angled=True).items:
            off += _off_axis(it.category, it.yaw)
            n += 1
    assert off / n >= 0.25, off / n
    # the f3d-v1 options give the layouts of generator 1.0 draw for draw (digest of the code before the hard content)
    h = hashlib.sha256()
    for i in range(100):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4])
        h.update(np.asarray(room.polygon, float).round(9).tobytes())
        for o in room.openings:
            h.update(np.array([o.wall, o.s0, o.s1, o.z0, o.z1]).round(9).tobytes())
        for it in furnish(room, rng).items:
            h.update(it.category.encode())
            h.update(np.array([it.x, it.y, it.z, it.yaw]).round(9).tobytes())
            h.update(it.mesh.vertices.round(9).tobytes())
    assert h.hexdigest() == "d5a67879732e7e499f4d60f0996606cd2bc3f717ad8008f58314fbec6ce741bd"


def _cast(r: Renderer, o, d):
    t, face, _ = r.cast(np.asarray(o, float), np.asarray([d], np.float32))
    return float(t[0]), int(face[0])


def test_open_doorways_show_a_neighbour_on_the_same_floor():
    n_open = n_closed = 0
    for i in range(30):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4])
        open_doorways(room, np.random.default_rng([i, 3]), 0.7)
        r = Renderer(room_mesh(room), np.full(room_mesh(room).n_faces, -1, np.int32))
        walls, th = room.walls(), room.wall_thickness
        for oi, o in enumerate(room.openings):
            if o.kind != "door":
                continue
            p0, p1, nin = walls[o.wall]
            d = (p1 - p0) / np.linalg.norm(p1 - p0)
            c = p0 + d * (o.s0 + o.s1) / 2
            t, _ = _cast(r, np.r_[c + 0.5 * nin, 1.0], np.r_[-nin, 0.0])  # horizontal ray out through the door
            nb = [b for b in room.neighbours if b.opening == oi]
            if o.leaf:
                n_closed += 1
                assert not nb and t < 0.5 + th  # the closed leaf
            else:
                n_open += 1
                assert len(nb) == 1 and nb[0].floor_z == 0.0 and t > 0.5 + th + 1.0  # depth goes on through the doorway
                S = Polygon(nb[0].polygon)
                assert S.distance(room.shape) >= th - 1e-9 and not S.intersects(room.shape)
                q = np.asarray(S.representative_point().coords[0])
                t, _ = _cast(r, np.r_[q, 1.0], [0, 0, -1.0])  # the neighbour's floor is the room's floor height
                assert abs(t - 1.0) < 1e-5
                t, _ = _cast(r, np.r_[c - nin * th / 2, 1.0], [0, 0, -1.0])  # and it continues under the doorway
                assert abs(t - 1.0) < 1e-5
        for a in range(len(room.neighbours)):
            for b in range(a + 1, len(room.neighbours)):
                assert not Polygon(room.neighbours[a].polygon).intersects(Polygon(room.neighbours[b].polygon))
    assert n_open >= 5 and n_closed >= 3


def test_clutter_keeps_off_every_furniture_volume_and_the_doors():
    kinds = set()
    for i in range(40):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4], np.random.default_rng([i, 4]), 0.5)
        L = furnish(room, rng, angled=True)
        items = L.items
        pieces = cl.add_clutter(L, np.random.default_rng([i, 5]), 1.0)
        doors = []
        for o in room.openings:
            if o.kind == "door":
                p0, p1, nin = room.walls()[o.wall]
                d = (p1 - p0) / np.linalg.norm(p1 - p0)
                a, b = p0 + d * o.s0, p0 + d * o.s1
                doors.append(Polygon([a, b, b + 0.8 * nin, a + 0.8 * nin]))
        for c in pieces:
            kinds.add(c.kind)
            fp = c.footprint()
            assert room.shape.buffer(1e-6).contains(fp), (i, c.kind)
            lo, hi = c.mesh.bounds  # the mesh lies in its box
            assert lo[2] >= c.z - 1e-9 and hi[2] <= c.z + c.size[2] + 1e-9
            assert fp.buffer(1e-6).contains(MultiPoint(c.mesh.vertices[:, :2]).convex_hull)
            z0, z1 = c.z, c.z + c.size[2]
            for k, it in enumerate(items):
                if k == c.on:  # standing on its top face, inside its footprint
                    assert abs(z0 - (it.z + it.size[2]) - 0.001) < 1e-9 and it.footprint().contains(fp)
                    continue
                if not (it.z < z1 and z0 < it.z + it.size[2]):
                    continue
                margin = {"floor": cl.FLOOR_MARGIN, "plant": cl.FLOOR_MARGIN, "rug": cl.RUG_MARGIN}.get(c.kind, GAP)
                assert fp.distance(it.footprint()) >= margin - 1e-6, (i, c.kind, it.category)
            if c.kind in ("floor", "plant"):
                assert not any(fp.intersects(d) for d in doors), (i, "door blocked")
            if c.kind == "rug":
                assert c.size[2] <= 0.015 + 1e-9 and 0.8 <= min(c.size[:2]) and max(c.size[:2]) <= 3.0
                assert np.all(c.mesh.materials == MAT_RUG)
            if c.kind == "wall":
                assert 1.0 < z1 < room.height
    assert kinds == {"floor", "plant", "rug", "top", "wall"}


@pytest.fixture(scope="module")
def hard_samples():
    out = []
    for j in range(6):
        for case, ref in generate_scene(2, "val", j, views_per_scene(2, "val", j), HARD):
            out.append((case, ref))
    return out


def test_hard_cases_keep_their_targets_free(hard_samples):
    n_clutter = 0
    for case, ref in hard_samples:
        W = build_scene(2, "val", ref.extra["scene_index"], ref.extra["scene_attempt"], HARD)
        k = ref.extra["target_instance"]
        assert k not in W.no_target  # nothing stands on the target
        n_clutter += ref.extra.get("clutter", 0)
        cats = [o["category"] for o in ref.objects]
        assert len(cats) == len(W.layout.items) - 1 + sum(c.kind != "rug" for c in W.clutter)
        it = W.layout.items[k]
        for c in W.clutter:  # no clutter inside the target's box (3D), none on its footprint at floor level
            if c.kind in ("floor", "plant", "rug"):
                assert c.footprint().distance(it.footprint()) > 0.02
            elif it.z < c.z + c.size[2] and c.z < it.z + it.size[2]:
                assert c.footprint().distance(it.footprint()) >= GAP - 1e-9
        u0, v0, u1, v1 = ref.extra["mask_rect"]
        assert case.scene.mask[v0:v1 + 1, u0:u1 + 1].all() and ref.extra["visible_pixels"] > 0
    assert n_clutter > 0


def test_hard_cases_are_reproduced_byte_for_byte(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        write_scene(str(d), 4, "test", 1, 0, 2, HARD)
    fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert fa == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file()) and len(fa) >= 30
    _, mismatch, errors = filecmp.cmpfiles(a, b, [str(f) for f in fa], shallow=False)
    assert mismatch == [] and errors == []


def test_textured_materials_vary_across_a_surface():
    K = np.array([[60.0, 0, 31.5], [0, 60.0, 31.5], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking straight down
    T[:3, 3] = [1.0, 1.0, 1.5]
    cam = Camera(K, T, 64, 64)
    stds = {}
    for mat in (MAT_PLAIN, MAT_TILES, MAT_WOOD, MAT_RUG):
        m = quad((-1, -1, 0), (3, -1, 0), (3, 3, 0), (-1, 3, 0), (180, 160, 140), mat)
        rgb, depth, inst, _ = Renderer(m, np.zeros(2, np.int32)).render(cam)
        assert np.all(depth > 0)
        stds[mat] = float(rgb[..., 0].astype(float).std())
    assert all(stds[m] > 2.5 * stds[MAT_PLAIN] for m in (MAT_TILES, MAT_WOOD, MAT_RUG)), stds  # plain: shading only
    wall = quad((0, 2, 0), (2, 2, 0), (2, 2, 2), (0, 2, 2), (200, 200, 200), MAT_STRIPES)  # a wall facing -y
    T2 = np.eye(4)
    T2[:3, :3] = np.stack([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]], 1)  # x right, y down (-z), z forward (+y)
    T2[:3, 3] = [1.0, 0.5, 1.0]
    rgb, depth, _, _ = Renderer(wall, np.zeros(2, np.int32)).render(Camera(K, T2, 64, 64))
    row = rgb[32, :, 0].astype(float)
    assert np.all(depth[32] > 0) and row.std() > 4.0 and rgb[:, 32, 0].astype(float).std() < 3.0  # vertical stripes
