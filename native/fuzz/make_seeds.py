# SPDX-License-Identifier: GPL-3.0-or-later
"""Writes the hand-made seeds of the fuzz corpus (corpus/seed-*) in fuzz_input.cpp's format.

Each seed starts the fuzzer on one hard case of DESIGN.md: leak checks from inside closed
meshes, shadow rays from a box floor (origins on split planes, signed-zero directions, rays
inside a plane), coplanar and identical triangles, tiny, huge and far-away scenes, and the ABI
probes. Run: python3 native/fuzz/make_seeds.py native/fuzz/corpus
"""
import os
import sys

MODES = {"soup": 0, "tetra": 1, "box": 2, "copies": 3}
SCALES = {"unit": 0, "tiny": 1, "huge": 2, "far": 3, "mixed": 4, "farhuge": 5}


def pos(g):
    """Position tag for the grid value g (a multiple of 1/8 in [-14, 13.875])."""
    tag = int(round(112 + g * 8))
    assert 0 <= tag < 224, g
    return tag


direction = pos  # directions use the same grid, without scale and offset


class Seed:
    def __init__(self, mode, scale="unit", per_ray=False, threads=False, invalid=False, cancel=False,
                 no_perfect=False, build_threads=False, options=0):
        flags = MODES[mode] | per_ray << 2 | threads << 3 | invalid << 4 | cancel << 5
        flags |= no_perfect << 6 | build_threads << 7
        self.mode, self.per_ray = mode, per_ray
        self.b = [flags, SCALES[scale], options]
        self.rays = []

    def tetra(self, *points):
        assert len(points) == 4
        for p in points:
            self.b += [pos(x) for x in p]

    def box(self, lo, hi, diagonals=0):
        self.b += [pos(x) for x in lo] + [pos(x) for x in hi] + [diagonals]

    def soup(self, vertices, triangles, copies=None):
        self.b.append(len(vertices))
        for v in vertices:
            self.b += [pos(x) for x in v]
        self.b.append(len(triangles))
        for t in triangles:
            self.b += list(t)
        if self.mode == "copies":
            self.b.append(copies or 0)

    # Origins ------------------------------------------------------------------------------
    @staticmethod
    def o_point(p):
        return [0] + [pos(x) for x in p]

    @staticmethod
    def o_inside(*weights):
        return [4] + list(weights)

    @staticmethod
    def o_floor(fx, fy, axis, high):
        """Box mode: a point of the face axis = lo (high=0) or hi (high=1)."""
        return [6, fx, fy, 8, axis, high]

    @staticmethod
    def o_surface(tri, a, b):
        return [3, tri, a, b]

    # Directions ---------------------------------------------------------------------------
    @staticmethod
    def d_vector(d):
        return [0] + [direction(x) for x in d]

    @staticmethod
    def d_vertex(i):
        return [1, i]

    @staticmethod
    def d_edge(i, j, exact_weight_index=1):
        return [2, i, j, exact_weight_index]

    @staticmethod
    def d_face(tri, a, b):
        return [3, tri, a, b]

    @staticmethod
    def d_axis(axis, negative, zero_signs=0):
        # bit 5 set: -1 along the axis; other components +0/-0 from zero_signs bits.
        b = axis | zero_signs << 2 | (32 if negative else 0)
        return [4, b] + ([] if negative else [direction(1)])

    @staticmethod
    def d_in_plane(d, axis, negative_zero=False):
        return [5] + [direction(x) for x in d] + [axis | (4 if negative_zero else 0)]

    @staticmethod
    def d_zero(nan_axis=None, signs=0):
        b = signs & 7
        if nan_axis is not None:
            b |= 8
            b = (b & ~7) | ((signs & 7) if (signs & 7) % 3 == nan_axis else nan_axis)
        return [7, b]

    def ray(self, origin, dir_, tmin=0, tmax=0):
        self.rays.append((origin, dir_, tmin, tmax))

    def bytes(self, weird_option=0):
        out = list(self.b) + [(len(self.rays) - 1) % 32]
        for i, (o, d, lo, hi) in enumerate(self.rays):
            out += o + d
            if i == 0 or self.per_ray:
                out += [lo, hi]
        out.append(weird_option)
        return bytes(out)


TET = [(-2, -2, -2), (3, -1, -1.5), (-1, 3, -0.5), (-0.5, -1, 3)]


def seeds():
    # Leak checks: rays from inside a closed tetrahedron aimed at its vertices and edges.
    for scale in ("unit", "tiny", "huge", "far", "mixed"):
        s = Seed("tetra", scale, threads=True)
        s.tetra(*TET)
        s.soup([], [])
        for i in range(4):
            s.ray(s.o_inside(1 + i, 3, 5, 7), s.d_vertex(i))
        for i, j in ((0, 1), (1, 2), (2, 3), (0, 3)):
            s.ray(s.o_inside(2, 2, 2, 2), s.d_edge(i, j))
        s.ray(s.o_inside(4, 1, 1, 1), s.d_axis(0, False))
        s.ray(s.o_inside(4, 1, 1, 1), s.d_axis(2, True, zero_signs=5))
        yield f"tetra-leaks-{scale}", s.bytes()
    # Box city floor: shadow rays from the floor and walls (origins on split planes), straight
    # up, along the floor (inside a plane), with +0 and -0 components.
    for scale in ("unit", "far", "huge"):
        s = Seed("box", scale, per_ray=True)
        s.box((-4, -4, 0), (4, 4, 6), diagonals=0b101010)
        s.soup([(-1, -1, 2), (1, -1, 2), (0, 1, 2), (-1, -1, 0), (2, -1, 0), (0, 2, 0)],
               [(8, 9, 10), (11, 12, 13)])
        s.ray(s.o_floor(5, 5, 2, 0), s.d_axis(2, False), 0, 0)
        s.ray(s.o_floor(7, 9, 2, 0), s.d_axis(2, False, zero_signs=3), 0, 0)
        s.ray(s.o_floor(7, 9, 2, 0), s.d_in_plane((1, 0.5, 0), 2), 0, 0)
        s.ray(s.o_floor(7, 9, 2, 0), s.d_in_plane((1, 0.5, 0), 2, negative_zero=True), 0, 0)
        s.ray(s.o_floor(3, 3, 0, 1), s.d_vector((-1, 0.25, 0.5)), 0, 0)
        s.ray(s.o_floor(7, 7, 2, 1), s.d_axis(2, True), 0, 0)
        s.ray(s.o_floor(2, 12, 1, 0), s.d_face(12, 80, 80), 4, 8)   # segment to a surface
        s.ray(s.o_point((0, 0, 0)), s.d_face(12, 60, 90), 0, 8)
        yield f"box-floor-{scale}", s.bytes()
    # Coplanar, overlapping and identical triangles; degenerate ones.
    s = Seed("copies", invalid=True, cancel=True)
    s.soup([(0, 0, 0), (4, 0, 0), (0, 4, 0), (1, 1, 0), (3, 1, 0), (1, 3, 0), (2, 2, 0)],
           [(0, 1, 2), (3, 4, 5), (0, 0, 1), (0, 6, 1), (2, 1, 0)], copies=40)
    s.ray(s.o_point((1, 1, 3)), s.d_face(0, 60, 60))
    s.ray(s.o_point((1, 1, 3)), s.d_face(1, 90, 40))
    s.ray(s.o_point((1, 1, 3)), s.d_vertex(6))
    s.ray(s.o_point((-1, 1, 0)), s.d_vector((1, 0, 0)))   # inside the plane of all triangles
    s.ray(s.o_point((1, 1, 3)), s.d_zero())
    s.ray(s.o_point((1, 1, 3)), s.d_zero(nan_axis=1))
    yield "copies-coplanar", s.bytes(weird_option=13)
    # Soup with every option variant and shallow depth limits.
    for options in (0x00, 0x05, 0x1a, 0x2f, 0xf3):
        s = Seed("soup", "unit", per_ray=True, no_perfect=options == 0xf3, build_threads=options == 0x1a,
                 options=options)
        s.soup([(-3, -3, 1), (3, -3, 1), (0, 3, 1), (-3, -3, -1), (3, 3, -1), (-3, 3, 2), (2, 2, 2)],
               [(0, 1, 2), (3, 4, 5), (1, 4, 6), (0, 5, 6)])
        for tri in range(4):
            s.ray(s.o_point((0.5, 0.25, 6)), s.d_face(tri, 70, 90), 0, 0)
            s.ray(s.o_surface(tri, 50, 50), s.d_vector((0.125, -0.25, 1)), 0, 1)
        yield f"soup-options-{options:02x}", s.bytes(weird_option=options % 16)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus")
    os.makedirs(out, exist_ok=True)
    for name, data in seeds():
        with open(os.path.join(out, f"seed-{name}"), "wb") as f:
            f.write(data)
    print(f"wrote {len(list(seeds()))} seeds to {out}")


if __name__ == "__main__":
    main()
