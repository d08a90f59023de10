# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender-like scenes: subdivided Suzanne (from bpy), a box city, a grass field, a room."""
import numpy as np

from .prims import MeshBuilder, boxes, cones, ground, grid_quad, sphere_triangles, spheres
from .spd import _view, teapot_mesh


# --- Suzanne: bpy's monkey with a Catmull-Clark subdivision modifier --------------------------
def suzanne(levels):
    """Closed? Suzanne's eyes are separate shells, but every shell is closed and smooth."""
    import bpy  # only this scene needs bpy; imported late because it takes a second

    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    obj = bpy.context.active_object
    mod = obj.modifiers.new("subsurf", "SUBSURF")
    mod.levels = levels
    mod.render_levels = levels
    dg = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(dg).to_mesh()
    mesh.calc_loop_triangles()
    V = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.attributes["position"].data.foreach_get("vector", V)
    T = np.empty(len(mesh.loop_triangles) * 3, np.int32)
    mesh.loop_triangles.foreach_get("vertices", T)
    obj.evaluated_get(dg).to_mesh_clear()
    mb = MeshBuilder().add(V.reshape(-1, 3), T.reshape(-1, 3))
    view = _view((0, -4.2, 0.6), (0, 0, 0), 45, (3, -4, 3), (-2, -3, 4), (1, 0, 0), (0, 0, 1))
    return (*mb.build(), view)


def suzanne_count(levels):
    return 968 * 4 ** levels  # 500 faces (468 quads, 32 triangles) -> 968 triangles before subdivision


# --- city: axis-aligned boxes on an axis-aligned ground (split-plane heavy) -------------------
def city(g):
    rng = np.random.default_rng(5)
    i, j = np.meshgrid(np.arange(g), np.arange(g), indexing="ij")
    i, j = i.ravel().astype(float), j.ravel().astype(float)
    # blocks of 1 x 1 on a pitch of 1.5: streets between them; towers on integer-ish heights so
    # many roofs share a plane
    h = np.maximum(0.5, np.round(np.exp(rng.normal(0.6, 0.6, len(i))) * 2) / 2)
    lo = np.stack([i * 1.5, j * 1.5, np.zeros_like(i)], -1)
    hi = lo + np.stack([np.ones_like(i), np.ones_like(i), h], -1)
    # a setback tower on each block, half its width
    lo2 = lo + np.stack([0.25 + 0 * i, 0.25 + 0 * i, h], -1)
    hi2 = lo2 + np.stack([0.5 + 0 * i, 0.5 + 0 * i, np.round(h * 0.5 * 2) / 2 + 0.5], -1)
    mb = MeshBuilder().add(*boxes(np.r_[lo, lo2], np.r_[hi, hi2]))
    span = g * 1.5
    mb.add(*ground((span / 2, span / 2), span / 2 + 2, 0.0))
    c = span / 2
    view = _view((-0.15 * span, -0.25 * span, 0.35 * span + 4), (c, c, 0), 50,
                 (c + 0.3 * span, c - 0.2 * span, 0.5 * span + 8), (c, c, 0.6 * span + 10),
                 (span / 10, 0, 0), (0, span / 10, 0))
    return (*mb.build(), view)


def city_count(g):
    return g * g * 24 + 2


# --- grass: thin blades, three triangles each -------------------------------------------------
def grass(blades):
    rng = np.random.default_rng(9)
    side = np.sqrt(blades) * 0.05  # about 400 blades per square unit
    base = np.c_[rng.uniform(0, side, (blades, 2)), np.zeros(blades)]
    yaw = rng.uniform(0, 2 * np.pi, blades)
    lean = rng.uniform(-0.3, 0.3, blades)
    h = rng.uniform(0.15, 0.35, blades)
    w = 0.006
    across = np.stack([np.cos(yaw), np.sin(yaw), 0 * yaw], -1)
    bend = np.stack([-np.sin(yaw), np.cos(yaw), 0 * yaw], -1)
    up = np.array([0, 0, 1.0])

    def at(s, half):
        return base + (s * h)[:, None] * up + (lean * s * s * h)[:, None] * bend + (half * w)[:, None] * across

    pts = [at(np.zeros(blades), np.full(blades, -1)), at(np.zeros(blades), np.ones(blades)),
           at(np.full(blades, 0.6), np.full(blades, -0.7)), at(np.full(blades, 0.6), np.full(blades, 0.7)),
           at(np.ones(blades), np.zeros(blades))]
    V = np.stack(pts, 1)  # (blades, 5, 3)
    T0 = np.array([[0, 1, 3], [0, 3, 2], [2, 3, 4]])
    T = T0[None] + (np.arange(blades) * 5)[:, None, None]
    mb = MeshBuilder().add(V.reshape(-1, 3), T.reshape(-1, 3)).add(*ground((side / 2, side / 2), side / 2 + 0.5, 0.0))
    c = side / 2
    view = _view((c - 0.6 * side, c - 0.7 * side, 0.6), (c, c, 0.1), 45, (c, c - side / 3, 3),
                 (c, c, 4), (1, 0, 0), (0, 1, 0))
    return (*mb.build(), view)


def grass_count(blades):
    return 3 * blades + 2


# --- room: a furnished interior ---------------------------------------------------------------
def room(detail):
    """A 6 x 5 x 3 room. detail scales everything curved and the number of books; about
    1000 * detail triangles."""
    rng = np.random.default_rng(13)
    mb = MeshBuilder()
    W, D, H = 6.0, 5.0, 3.0
    cells = max(1, int(np.sqrt(detail)))
    # floor, ceiling and four walls face inwards; the walls are thin closed boxes
    mb.add(*grid_quad([0, 0, 0], [W, 0, 0], [0, D, 0], cells, cells))
    mb.add(*grid_quad([0, 0, H], [0, D, 0], [W, 0, 0], cells, cells))
    mb.add(*boxes([[-0.1, 0, 0], [W, 0, 0], [0, -0.1, 0], [0, D, 0]],
                  [[0, D, H], [W + 0.1, D, H], [W, 0, H], [W, D + 0.1, H]]))
    # table with four legs; chairs around it
    lo, hi = [], []
    tx, ty = 3.0, 2.5
    lo.append([tx - 1, ty - 0.6, 0.72]); hi.append([tx + 1, ty + 0.6, 0.78])
    for sx in (-1, 1):
        for sy in (-1, 1):
            lo.append([tx + sx * 0.9 - 0.04, ty + sy * 0.5 - 0.04, 0]); hi.append([tx + sx * 0.9 + 0.04, ty + sy * 0.5 + 0.04, 0.72])
    for cx, cy, back in [(tx - 0.5, ty - 1.0, -1), (tx + 0.5, ty - 1.0, -1), (tx - 0.5, ty + 1.0, 1), (tx + 0.5, ty + 1.0, 1)]:
        lo.append([cx - 0.22, cy - 0.22, 0.42]); hi.append([cx + 0.22, cy + 0.22, 0.46])
        by = cy + back * 0.2
        lo.append([cx - 0.22, min(by, by + back * 0.04), 0.46]); hi.append([cx + 0.22, max(by, by + back * 0.04), 0.95])
        for sx in (-1, 1):
            for sy in (-1, 1):
                lo.append([cx + sx * 0.19 - 0.02, cy + sy * 0.19 - 0.02, 0]); hi.append([cx + sx * 0.19 + 0.02, cy + sy * 0.19 + 0.02, 0.42])
    # sofa against the back wall, rug, bookshelf with books along the left wall
    lo += [[1.5, 4.1, 0], [1.5, 4.6, 0.4], [1.3, 4.1, 0], [4.5, 4.1, 0]]
    hi += [[4.5, 4.9, 0.4], [4.5, 4.9, 0.9], [1.5, 4.9, 0.6], [4.7, 4.9, 0.6]]
    lo.append([1.8, 1.4, 0]); hi.append([4.2, 3.6, 0.01])
    shelves = 5
    for k in range(shelves + 1):
        lo.append([0.0, 0.5, 0.05 + k * 0.45]); hi.append([0.35, 3.5, 0.08 + k * 0.45])
    books = max(10, detail * 8)
    per_shelf = books // shelves
    for k in range(shelves):
        widths = rng.uniform(0.02, 0.06, per_shelf)
        widths *= min(1.0, 2.9 / widths.sum())
        y = 0.55 + np.concatenate([[0], np.cumsum(widths)[:-1]])
        heights = rng.uniform(0.22, 0.38, per_shelf)
        depth = rng.uniform(0.2, 0.3, per_shelf)
        z0 = 0.08 + k * 0.45
        lo += list(np.stack([0.02 + 0 * y, y, z0 + 0 * y], -1))
        hi += list(np.stack([0.02 + depth, y + widths * 0.95, z0 + heights], -1))
    mb.add(*boxes(np.array(lo), np.array(hi)))
    # a teapot and a bowl of fruit on the table, a floor lamp in the corner
    n = max(4, int(np.sqrt(detail * 250 / 64)))
    mb.add(*teapot_mesh(n, lambda P: P * 0.08 + np.array([tx - 0.4, ty, 0.78])))
    s = max(8, int(np.sqrt(detail * 150 / 12)) * 2 // 2)
    fruit = np.c_[tx + 0.4 + rng.uniform(-0.15, 0.15, 12), ty + rng.uniform(-0.15, 0.15, 12), 0.84 + rng.uniform(0, 0.08, 12)]
    mb.add(*spheres(fruit, 0.05, s))
    mb.add(*cones([[tx + 0.4, ty, 0.78]], [[tx + 0.4, ty, 0.86]], 0.08, 0.2, 2 * s))
    mb.add(*cones([[5.5, 4.5, 0], [5.5, 4.5, 1.5]], [[5.5, 4.5, 1.5], [5.5, 4.5, 1.8]], [0.02, 0.25], [0.02, 0.12], 2 * s))
    view = _view((5.6, 0.4, 1.7), (2.0, 3.2, 0.8), 70, (3.0, 2.5, 2.6), (3.0, 2.5, 2.95), (0.6, 0, 0), (0, 0.6, 0))
    return (*mb.build(), view)


def room_count(detail):
    cells = max(1, int(np.sqrt(detail)))
    books = max(10, detail * 8)
    n = max(4, int(np.sqrt(detail * 250 / 64)))
    s = max(8, int(np.sqrt(detail * 150 / 12)) * 2 // 2)
    boxes_ = 4 + 5 + 4 * 6 + 5 + 6 + (books // 5) * 5  # walls, table, chairs, sofa and rug, shelves, books
    return 4 * cells * cells + 12 * boxes_ + 64 * n * n + 12 * sphere_triangles(s) + 3 * 8 * s


INTERIORS = {
    "suzanne": (suzanne, suzanne_count, [(lv,) for lv in range(1, 6)]),
    "city": (city, city_count, [(g,) for g in range(10, 320, 5)]),
    "grass": (grass, grass_count, [(b,) for b in (3000, 10000, 30000, 100000, 330000)]),
    "room": (room, room_count, [(d,) for d in (10, 20, 50, 100, 200, 500, 1000, 2000)]),
}
