# SPDX-License-Identifier: GPL-3.0-or-later
"""Stratified, seeded 2D sample patterns in [0, 1)^2 and the maps from the square to shapes."""
import numpy as np


def stratified_square(count, seed):
    """`count` points in [0,1)^2, one per stratum: a jittered k x k grid when count is a square,
    else Latin hypercube (one point per row and column stratum). Deterministic in `seed`."""
    if count < 1:
        raise ValueError(f"sample count must be at least 1, got {count}")
    rng = np.random.default_rng(seed)
    k = int(round(np.sqrt(count)))
    if k * k == count:
        i, j = np.divmod(np.arange(count), k)
        u = (j + rng.random(count)) / k
        v = (i + rng.random(count)) / k
    else:
        u = (np.arange(count) + rng.random(count)) / count
        v = (rng.permutation(count) + rng.random(count)) / count
    return np.stack([u, v], axis=1)


def rotations(count, seed, first=0):
    """Per-receiver Cranley-Patterson shifts in [0,1)^2, so neighbouring vertices do not share
    one pattern (no banding) while the result stays deterministic: those of receivers first to
    first + count - 1 of one sequence, the same however a bake slices its receivers."""
    stream = np.random.PCG64(seed + 0x5157)  # default_rng's generator, from the same seed
    stream.advance(2 * first)  # one 64-bit draw per float64
    return np.random.Generator(stream).random((count, 2))


def shifted(pattern, shift):
    """pattern (S,2) shifted by shift (V,2) modulo 1 -> (V,S,2)."""
    v, s = len(shift), len(pattern)
    # Both as whole (V, S*2) arrays: numpy adds arrays of one shape several times faster than
    # it broadcasts over an axis of 2.
    out = np.tile(np.asarray(pattern, np.float64).reshape(1, 2 * s), (v, 1))
    out += np.tile(np.asarray(shift, np.float64), (1, s))
    # x mod 1 for x >= 0, as np.mod gives it (both are exact), at a fraction of its cost.
    out -= np.floor(out)
    return out.reshape(v, s, 2)


def square_to_disk(uv):
    """Shirley-Chiu concentric map: stratification survives, area is preserved. Unit disk."""
    a = 2.0 * uv[..., 0] - 1.0
    b = 2.0 * uv[..., 1] - 1.0
    out = np.empty(uv.shape, np.float64)
    first = np.abs(a) > np.abs(b)
    # r is the larger of a, b in magnitude, and the angle's ratio is the other over it: one
    # division per sample instead of both.
    r = np.where(first, a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(first, b, a) / r
    ratio *= np.pi / 4
    phi = np.where(first, ratio, (np.pi / 2) - ratio)
    phi[(a == 0) & (b == 0)] = 0.0
    np.multiply(r, np.cos(phi), out=out[..., 0])
    np.multiply(r, np.sin(phi), out=out[..., 1])
    return out


def square_to_cone(uv, half_angle):
    """Uniform directions (by solid angle) within `half_angle` of +Z: (...,3) unit vectors."""
    cos_max = np.cos(half_angle)
    cos_t = 1.0 - uv[..., 0] * (1.0 - cos_max)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    phi = 2.0 * np.pi * uv[..., 1]
    return np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], axis=-1)
