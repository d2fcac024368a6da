"""Procedural furniture: 17 categories, each a mesh built from parts with realistic size ranges.

Every builder takes a ``numpy.random.Generator`` and returns a ``Mesh`` in the case format's object
frame: origin at the centre of the bottom face of the bounding box, z up, the front facing +x (the
back, the side that goes against a wall, at -x). Sizes are metres: x = depth (front-back),
y = width, z = height. ``build(category, rng)`` is the entry point; ``CATEGORIES`` lists them and
``SUPPORT`` says which hang from the ceiling.
"""
from __future__ import annotations

import numpy as np

from gopi_geo.categories import rule

from .mesh import MAT_FABRIC, Mesh, box, box_minmax, concat, cylinder

WOODS = np.array([[150, 111, 72], [110, 76, 48], [190, 150, 105], [80, 58, 40], [205, 180, 140], [60, 45, 35]])
FABRICS = np.array([[120, 130, 145], [150, 60, 55], [70, 95, 80], [190, 180, 160], [60, 70, 110], [200, 150, 90],
                    [90, 90, 90], [160, 120, 150]])
PAINTS = np.array([[235, 235, 230], [40, 40, 45], [200, 205, 210], [170, 190, 200], [220, 210, 190]])
METALS = np.array([[60, 60, 65], [170, 170, 175], [30, 30, 30], [190, 160, 90]])


def _pick(rng, palette, jitter: int = 12) -> np.ndarray:
    c = palette[rng.integers(len(palette))].astype(np.int64) + rng.integers(-jitter, jitter + 1, 3)
    return np.clip(c, 0, 255).astype(np.uint8)


def _u(rng, lo, hi) -> float:
    return float(rng.uniform(lo, hi))


def _legs(dx, dy, h, t, color, inset=0.02, round_legs=False):
    """Four legs under a top of half-extents dx, dy (centred at the origin), height h, thickness t."""
    out = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            cx, cy = sx * (dx - inset - t / 2), sy * (dy - inset - t / 2)
            if round_legs:
                out.append(cylinder((cx, cy, 0), t / 2, h, color, segments=8))
            else:
                out.append(box((cx, cy, h / 2), (t, t, h), color))
    return out


def bed(rng):
    L, W = _u(rng, 1.95, 2.2), float(rng.choice([0.95, 1.25, 1.45, 1.65, 1.85])) + _u(rng, -0.03, 0.03)
    frame_h, matt = _u(rng, 0.25, 0.35), _u(rng, 0.18, 0.26)
    head_h, head_t = _u(rng, 0.85, 1.2), _u(rng, 0.05, 0.1)
    wood, sheet, pillow = _pick(rng, WOODS), _pick(rng, PAINTS[[0, 2, 3, 4]]), _pick(rng, PAINTS[[0, 4]])
    x0 = -L / 2
    parts = [box_minmax((x0, -W / 2, 0), (x0 + head_t, W / 2, head_h), wood),
             box_minmax((x0 + head_t, -W / 2, 0.0), (L / 2, W / 2, frame_h), wood),
             box_minmax((x0 + head_t + 0.01, -W / 2 + 0.02, frame_h), (L / 2 - 0.02, W / 2 - 0.02, frame_h + matt), sheet, MAT_FABRIC)]
    n_p = 1 if W < 1.2 else 2
    pw = (W - 0.15) / n_p
    for k in range(n_p):
        yc = -W / 2 + 0.075 + pw * (k + 0.5)
        parts.append(box((x0 + head_t + 0.22, yc, frame_h + matt + 0.06), (0.32, pw - 0.08, 0.12), pillow, material=MAT_FABRIC))
    if rng.random() < 0.7:  # blanket over the foot end
        bl = _pick(rng, FABRICS)
        parts.append(box_minmax((L / 2 - _u(rng, 0.6, 1.1), -W / 2, frame_h + matt - 0.1), (L / 2 + 0.0, W / 2, frame_h + matt + 0.03), bl, MAT_FABRIC))
    return parts


def _case_with_drawers(D, W, H, n_rows, n_cols, body, front, handle, plinth=0.06, legs=False):
    parts = []
    base = plinth
    if legs:
        parts += _legs(D / 2, W / 2, plinth, 0.04, body)
    else:
        parts.append(box_minmax((-D / 2 + 0.03, -W / 2 + 0.03, 0), (D / 2 - 0.03, W / 2 - 0.03, plinth), body))
    parts.append(box_minmax((-D / 2, -W / 2, base), (D / 2 - 0.02, W / 2, H), body))
    gap = 0.008
    rh = (H - base - 0.02) / n_rows
    cw = (W - 0.02) / n_cols
    for r in range(n_rows):
        for c in range(n_cols):
            z0 = base + 0.01 + r * rh + gap
            y0 = -W / 2 + 0.01 + c * cw + gap
            parts.append(box_minmax((D / 2 - 0.02, y0, z0), (D / 2, y0 + cw - 2 * gap, z0 + rh - 2 * gap), front))
            parts.append(box_minmax((D / 2 - 0.001, y0 + cw / 2 - 0.06, z0 + rh * 0.7), (D / 2, y0 + cw / 2 + 0.04, z0 + rh * 0.7 + 0.02), handle))
    return parts


def nightstand(rng):
    D, W, H = _u(rng, 0.35, 0.45), _u(rng, 0.4, 0.55), _u(rng, 0.45, 0.62)
    wood = _pick(rng, WOODS)
    return _case_with_drawers(D, W, H, int(rng.integers(1, 3)), 1, wood, _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, METALS),
                              plinth=_u(rng, 0.05, 0.15), legs=rng.random() < 0.5)


def dresser(rng):
    D, W, H = _u(rng, 0.42, 0.55), _u(rng, 0.9, 1.5), _u(rng, 0.75, 0.95)
    wood = _pick(rng, WOODS)
    return _case_with_drawers(D, W, H, int(rng.integers(3, 5)), int(rng.integers(1, 3)), wood, _pick(rng, np.vstack([WOODS, PAINTS])),
                              _pick(rng, METALS), plinth=_u(rng, 0.05, 0.12), legs=rng.random() < 0.4)


def _doors_case(D, W, H, n_doors, body, front, handle, plinth):
    parts = [box_minmax((-D / 2 + 0.02, -W / 2 + 0.02, 0), (D / 2 - 0.04, W / 2 - 0.02, plinth), body),
             box_minmax((-D / 2, -W / 2, plinth), (D / 2 - 0.02, W / 2, H), body)]
    dw = (W - 0.02) / n_doors
    for k in range(n_doors):
        y0 = -W / 2 + 0.01 + k * dw + 0.004
        parts.append(box_minmax((D / 2 - 0.02, y0, plinth + 0.01), (D / 2, y0 + dw - 0.008, H - 0.01), front))
        hy = y0 + (dw - 0.06 if k % 2 == 0 else 0.04)
        zc = plinth + (H - plinth) * 0.55
        parts.append(box_minmax((D / 2 - 0.001, hy, zc - 0.12), (D / 2, hy + 0.02, zc + 0.12), handle))
    return parts


def wardrobe(rng):
    D, W, H = _u(rng, 0.55, 0.65), _u(rng, 1.0, 2.0), _u(rng, 1.9, 2.3)
    body = _pick(rng, np.vstack([WOODS, PAINTS]))
    front = body if rng.random() < 0.6 else _pick(rng, np.vstack([WOODS, PAINTS]))
    return _doors_case(D, W, H, int(np.clip(round(W / 0.5), 2, 4)), body, front, _pick(rng, METALS), _u(rng, 0.05, 0.1))


def cabinet(rng):
    D, W, H = _u(rng, 0.38, 0.5), _u(rng, 0.6, 1.2), _u(rng, 0.8, 1.2)
    body = _pick(rng, np.vstack([WOODS, PAINTS]))
    return _doors_case(D, W, H, 2 if W > 0.7 else 1, body, _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, METALS), _u(rng, 0.05, 0.12))


def bookshelf(rng):
    D, W, H = _u(rng, 0.28, 0.4), _u(rng, 0.6, 1.2), _u(rng, 1.5, 2.1)
    wood = _pick(rng, np.vstack([WOODS, PAINTS]))
    t = 0.025
    parts = [box_minmax((-D / 2, -W / 2, 0), (-D / 2 + 0.012, W / 2, H), wood),
             box_minmax((-D / 2, -W / 2, 0), (D / 2, -W / 2 + t, H), wood),
             box_minmax((-D / 2, W / 2 - t, 0), (D / 2, W / 2, H), wood)]
    n = int(rng.integers(4, 7))
    zs = np.linspace(0.05, H - t, n)
    for z in zs:
        parts.append(box_minmax((-D / 2, -W / 2 + t, z), (D / 2, W / 2 - t, z + t), wood))
    for z0, z1 in zip(zs[:-1], zs[1:]):  # rows of books
        y = -W / 2 + t + 0.01
        while y < W / 2 - t - 0.06:
            bw = _u(rng, 0.02, 0.05)
            bh = min(_u(rng, 0.15, 0.3), z1 - z0 - t - 0.01)
            if rng.random() < 0.8 and bh > 0.05:
                parts.append(box_minmax((-D / 2 + 0.03, y, z0 + t), (D / 2 - _u(rng, 0.02, 0.06), y + bw, z0 + t + bh), _pick(rng, FABRICS, 30)))
            y += bw + 0.003
    return parts


def desk(rng):
    D, W, H = _u(rng, 0.55, 0.75), _u(rng, 1.0, 1.6), _u(rng, 0.72, 0.78)
    top, leg = _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, np.vstack([METALS, WOODS]))
    tt = _u(rng, 0.025, 0.04)
    parts = [box_minmax((-D / 2, -W / 2, H - tt), (D / 2, W / 2, H), top)]
    if rng.random() < 0.5:
        parts += _legs(D / 2, W / 2, H - tt, 0.045, leg)
    else:  # one drawer pedestal plus two legs
        pw = _u(rng, 0.35, 0.45)
        parts.append(box_minmax((-D / 2 + 0.02, W / 2 - pw, 0), (D / 2 - 0.02, W / 2 - 0.01, H - tt), top))
        for k in range(3):
            z0 = 0.05 + k * (H - tt - 0.05) / 3
            parts.append(box_minmax((D / 2 - 0.02, W / 2 - pw + 0.01, z0 + 0.01), (D / 2 - 0.005, W / 2 - 0.02, z0 + (H - tt - 0.05) / 3 - 0.01), leg))
        parts.append(box_minmax((-D / 2 + 0.02, -W / 2 + 0.02, 0), (-D / 2 + 0.07, -W / 2 + 0.07, H - tt), leg))
        parts.append(box_minmax((D / 2 - 0.07, -W / 2 + 0.02, 0), (D / 2 - 0.02, -W / 2 + 0.07, H - tt), leg))
    return parts


def chair(rng):
    D, W, H = _u(rng, 0.44, 0.54), _u(rng, 0.42, 0.5), _u(rng, 0.8, 0.98)
    sh = _u(rng, 0.43, 0.48)
    wood, seat = _pick(rng, WOODS), _pick(rng, np.vstack([FABRICS, WOODS]))
    lt = _u(rng, 0.03, 0.045)
    parts = _legs(D / 2, W / 2, sh - 0.04, lt, wood, inset=0.01, round_legs=rng.random() < 0.3)
    parts.append(box_minmax((-D / 2, -W / 2, sh - 0.04), (D / 2, W / 2, sh), seat, MAT_FABRIC))
    bt = _u(rng, 0.025, 0.05)
    parts.append(box_minmax((-D / 2, -W / 2 + 0.01, sh), (-D / 2 + bt, -W / 2 + 0.01 + lt, H), wood))
    parts.append(box_minmax((-D / 2, W / 2 - 0.01 - lt, sh), (-D / 2 + bt, W / 2 - 0.01, H), wood))
    parts.append(box_minmax((-D / 2, -W / 2 + 0.01, H - _u(rng, 0.15, 0.3)), (-D / 2 + bt, W / 2 - 0.01, H), seat if rng.random() < 0.5 else wood))
    return parts


def office_chair(rng):
    D, W, H = _u(rng, 0.55, 0.65), _u(rng, 0.55, 0.65), _u(rng, 0.9, 1.15)
    sh = _u(rng, 0.45, 0.52)
    metal, fab = _pick(rng, METALS), _pick(rng, FABRICS)
    r = min(D, W) / 2 - 0.01
    parts = []
    for k in range(5):  # star base
        a = 2 * np.pi * k / 5
        parts.append(box((np.cos(a) * r / 2, np.sin(a) * r / 2, 0.05), (r, 0.05, 0.04), metal, yaw=a))
        parts.append(cylinder((np.cos(a) * (r - 0.03), np.sin(a) * (r - 0.03), 0), 0.025, 0.05, (20, 20, 20), segments=8))
    parts.append(cylinder((0, 0, 0.07), 0.03, sh - 0.15, metal, segments=10))
    parts.append(box_minmax((-D / 2 + 0.06, -W / 2 + 0.05, sh - 0.08), (D / 2 - 0.02, W / 2 - 0.05, sh), fab, MAT_FABRIC))
    parts.append(box_minmax((-D / 2, -W / 2 + 0.07, sh + 0.05), (-D / 2 + 0.06, W / 2 - 0.07, H), fab, MAT_FABRIC))
    parts.append(box_minmax((-D / 2 + 0.06, -0.03, sh - 0.08), (-D / 2 + 0.1, 0.03, sh + 0.15), metal))
    if rng.random() < 0.6:  # arm rests
        for s in (-1, 1):
            parts.append(box_minmax((-D / 2 + 0.1, s * (W / 2 - 0.05) - 0.025, sh + 0.18), (D / 2 - 0.12, s * (W / 2 - 0.05) + 0.025, sh + 0.21), metal))
            parts.append(box_minmax((-0.02, s * (W / 2 - 0.05) - 0.015, sh), (0.02, s * (W / 2 - 0.05) + 0.015, sh + 0.18), metal))
    return parts


def _upholstered(rng, D, W, H, n_seats):
    fab, leg = _pick(rng, FABRICS), _pick(rng, np.vstack([WOODS, METALS]))
    lh = _u(rng, 0.04, 0.15)
    sh = _u(rng, 0.4, 0.46)
    arm_w, arm_h, back_t = _u(rng, 0.1, 0.22), _u(rng, 0.55, 0.68), _u(rng, 0.15, 0.25)
    parts = _legs(D / 2, W / 2, lh, 0.04, leg, inset=0.03)
    parts.append(box_minmax((-D / 2, -W / 2, lh), (D / 2, W / 2, sh - 0.12), fab, MAT_FABRIC))
    parts.append(box_minmax((-D / 2, -W / 2, sh - 0.12), (-D / 2 + back_t, W / 2, H), fab, MAT_FABRIC))
    for s in (-1, 1):
        parts.append(box_minmax((-D / 2, -W / 2 if s < 0 else W / 2 - arm_w, sh - 0.12), (D / 2, -W / 2 + arm_w if s < 0 else W / 2, arm_h), fab, MAT_FABRIC))
    cush = _pick(rng, FABRICS, 20) if rng.random() < 0.3 else fab
    cw = (W - 2 * arm_w) / n_seats
    for k in range(n_seats):
        y0 = -W / 2 + arm_w + k * cw
        parts.append(box_minmax((-D / 2 + back_t, y0 + 0.005, sh - 0.12), (D / 2 - 0.01, y0 + cw - 0.005, sh), cush, MAT_FABRIC))
        parts.append(box_minmax((-D / 2 + back_t, y0 + 0.01, sh), (-D / 2 + back_t + 0.14, y0 + cw - 0.01, H - 0.06), cush, MAT_FABRIC))
    return parts


def armchair(rng):
    return _upholstered(rng, _u(rng, 0.75, 0.9), _u(rng, 0.72, 0.95), _u(rng, 0.75, 0.95), 1)


def sofa(rng):
    W = _u(rng, 1.6, 2.6)
    return _upholstered(rng, _u(rng, 0.85, 1.0), W, _u(rng, 0.75, 0.9), 2 if W < 2.0 else 3)


def coffee_table(rng):
    D, W, H = _u(rng, 0.5, 0.8), _u(rng, 0.9, 1.3), _u(rng, 0.35, 0.48)
    top, leg = _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, np.vstack([WOODS, METALS]))
    tt = _u(rng, 0.03, 0.06)
    parts = [box_minmax((-D / 2, -W / 2, H - tt), (D / 2, W / 2, H), top)] + _legs(D / 2, W / 2, H - tt, 0.05, leg)
    if rng.random() < 0.5:
        parts.append(box_minmax((-D / 2 + 0.05, -W / 2 + 0.05, 0.08), (D / 2 - 0.05, W / 2 - 0.05, 0.1), top))
    return parts


def tv_stand(rng):
    D, W, H = _u(rng, 0.35, 0.5), _u(rng, 1.2, 2.0), _u(rng, 0.4, 0.6)
    body, metal = _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, METALS)
    parts = _case_with_drawers(D, W, H, 1, int(rng.integers(2, 4)), body, _pick(rng, np.vstack([WOODS, PAINTS])), metal, plinth=_u(rng, 0.04, 0.12),
                               legs=rng.random() < 0.5)
    if rng.random() < 0.8:  # a TV on top (part of the stand's instance)
        tw = min(W - 0.1, _u(rng, 0.9, 1.45))
        th = tw * 9 / 16
        parts.append(box_minmax((-0.1, -0.12, H), (0.02, 0.12, H + 0.02), (25, 25, 25)))
        parts.append(box_minmax((-0.06, -0.03, H + 0.02), (-0.02, 0.03, H + 0.1), (25, 25, 25)))
        parts.append(box_minmax((-0.05, -tw / 2, H + 0.08), (-0.01, tw / 2, H + 0.08 + th), (15, 15, 18), ))
    return parts


def dining_table(rng):
    D, W, H = _u(rng, 0.8, 1.0), _u(rng, 1.2, 2.0), _u(rng, 0.73, 0.77)
    top, leg = _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, np.vstack([WOODS, METALS]))
    tt = _u(rng, 0.03, 0.05)
    parts = [box_minmax((-D / 2, -W / 2, H - tt), (D / 2, W / 2, H), top),
             box_minmax((-D / 2 + 0.06, -W / 2 + 0.06, H - tt - 0.08), (D / 2 - 0.06, W / 2 - 0.06, H - tt), top)]
    return parts + _legs(D / 2, W / 2, H - tt, _u(rng, 0.05, 0.08), leg, inset=0.04)


def round_table(rng):
    R, H = _u(rng, 0.35, 0.55), _u(rng, 0.72, 0.76)
    top, leg = _pick(rng, np.vstack([WOODS, PAINTS])), _pick(rng, np.vstack([WOODS, METALS]))
    tt = _u(rng, 0.03, 0.05)
    parts = [cylinder((0, 0, H - tt), R, tt, top, segments=28)]
    if rng.random() < 0.5:
        parts += [cylinder((0, 0, 0), R * 0.55, 0.03, leg, segments=20), cylinder((0, 0, 0.03), 0.05, H - tt - 0.03, leg, segments=12)]
    else:
        d = R / np.sqrt(2) * 0.8
        parts += [cylinder((sx * d, sy * d, 0), 0.025, H - tt, leg, segments=8) for sx in (-1, 1) for sy in (-1, 1)]
    return parts


def ceiling_lamp(rng):
    """Pendant: shade (bottom at z = 0) on a cord of length ``drop`` up to the ceiling canopy."""
    r, sh = _u(rng, 0.15, 0.3), _u(rng, 0.15, 0.35)
    drop = _u(rng, 0.3, 0.8)
    shade, metal = _pick(rng, np.vstack([PAINTS, FABRICS])), _pick(rng, METALS)
    parts = [cylinder((0, 0, 0), r, sh, shade, segments=20, radius_top=r * _u(rng, 0.3, 0.9)),
             cylinder((0, 0, -0.0), r * 0.3, 0.02, (250, 245, 200), segments=12),
             cylinder((0, 0, sh), 0.006, drop, metal, segments=6),
             cylinder((0, 0, sh + drop - 0.03), 0.06, 0.03, metal, segments=12)]
    return parts


def floor_lamp(rng):
    H, r = _u(rng, 1.4, 1.8), _u(rng, 0.15, 0.24)
    metal, shade = _pick(rng, METALS), _pick(rng, np.vstack([PAINTS, FABRICS]))
    return [cylinder((0, 0, 0), r * 0.9, 0.03, metal, segments=16), cylinder((0, 0, 0.03), 0.012, H - 0.3, metal, segments=6),
            cylinder((0, 0, H - 0.3), r, 0.3, shade, segments=18, radius_top=r * 0.7)]


BUILDERS = {
    "bed": bed, "nightstand": nightstand, "wardrobe": wardrobe, "dresser": dresser, "desk": desk, "chair": chair,
    "office_chair": office_chair, "armchair": armchair, "sofa": sofa, "coffee_table": coffee_table, "tv_stand": tv_stand,
    "dining_table": dining_table, "round_table": round_table, "bookshelf": bookshelf, "cabinet": cabinet,
    "ceiling_lamp": ceiling_lamp, "floor_lamp": floor_lamp,
}
CATEGORIES = tuple(BUILDERS)
SUPPORT = {c: rule(c).support for c in CATEGORIES}  # from the core's category table


def build(category: str, rng: np.random.Generator) -> Mesh:
    """A new instance of ``category`` in the object frame (origin bottom centre of its box, front +x)."""
    if category not in BUILDERS:
        from gopi_geo.errors import GopiInputError

        raise GopiInputError("category", f"unknown furniture category {category!r}; known: {', '.join(CATEGORIES)}")
    m = concat(BUILDERS[category](rng))
    lo, hi = m.bounds
    shift = -np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return Mesh(m.vertices + shift, m.faces, m.colors, m.materials)
