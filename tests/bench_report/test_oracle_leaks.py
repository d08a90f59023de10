# SPDX-License-Identifier: GPL-3.0-or-later
"""bench/oracle.py: a leak is an answer beyond a surface the ray surely meets.

The case is a real one, from the bench's grass-9k camera rays (ray 24594): it passes 0.2 of a
float32 ulp outside a blade's free edge. Exact arithmetic says it misses the blade and meets the
ground behind it; embreex hit the blade, sightline the ground, and `claimed` accepts both (its
16-ulp tolerance). Until the exact check, that counted as a leak of sightline's."""
import numpy as np

from bench import engines, oracle, rays

GROUND = [[-0.5, -0.5, 0.0], [3.2386128902435303, -0.5, 0.0], [3.2386128902435303, 3.2386128902435303, 0.0]]
BLADE = [[2.1614596843719482, 1.1846474409103394, 0.0], [2.167302131652832, 1.1670639514923096, 0.2029770463705063],
         [2.172498941421509, 1.1736633777618408, 0.2029770463705063]]
EYE = [-0.273861289024353, -0.547722578048706, 0.6000000238418579]
GRAZE = [0.8262941241264343, 0.586101770401001, -0.1851874589920044]
V = np.array(GROUND + BLADE, np.float32)
T = np.array([[0, 1, 2], [3, 4, 5]], np.int32)
GROUND_ID, BLADE_ID = 0, 1


def ray_set(directions):
    D = np.array(directions, np.float32)
    return rays.RaySet("camera", "intersect", np.array([EYE] * len(D), np.float32), D)


def toward_blade():
    """From the eye to the blade's centre: it meets the blade well inside its edges."""
    d = V[3:].astype(np.float64).mean(0) - np.array(EYE)
    return (d / np.linalg.norm(d)).tolist()


def answers(rs, prims):
    """An engine's Result claiming `prims`, with t from the claimed triangles in double."""
    prim = np.array(prims, np.int32)
    t64, _ = oracle.claimed(V, T, rs, prim)
    return engines.Result(t=np.where(prim >= 0, t64, np.inf).astype(np.float32), prim=prim)


def test_exact_arithmetic_sees_the_graze_miss_the_blade():
    assert oracle.exact_hit_t(V, T, EYE, GRAZE, BLADE_ID) is None
    t = oracle.exact_hit_t(V, T, EYE, GRAZE, GROUND_ID)
    assert abs(float(t) - 3.2399603467) < 1e-9
    # ...which `claimed` cannot tell: both claims pass its float32 tolerance
    rs = ray_set([GRAZE, GRAZE])
    _, valid = oracle.claimed(V, T, rs, np.array([BLADE_ID, GROUND_ID], np.int32))
    assert valid.all()


def test_exact_hit_on_an_edge_in_a_plane_and_within_bounds():
    V1 = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    T1 = np.array([[0, 1, 2]], np.int32)
    assert oracle.exact_hit_t(V1, T1, [0.5, 0.0, 1.0], [0, 0, -1], 0) == 1  # on the edge y = 0
    assert oracle.exact_hit_t(V1, T1, [0.5, 0.5, 1.0], [0, 0, -1], 0) == 1  # on the long edge
    assert oracle.exact_hit_t(V1, T1, [0.5, 0.5, -1.0], [0, 0, 1], 0) == 1  # from the back
    assert oracle.exact_hit_t(V1, T1, [0.5, -2 ** -30, 1.0], [0, 0, -1], 0) is None
    assert oracle.exact_hit_t(V1, T1, [-1.0, 0.25, 0.0], [1, 0, 0], 0) is None  # in its plane
    assert oracle.exact_hit_t(V1, T1, [0.2, 0.2, 1.0], [0, 0, -1], 0, tmax=0.5) is None
    assert oracle.exact_hit_t(V1, T1, [0.2, 0.2, 1.0], [0, 0, -1], 0, tmin=1.5) is None


def test_a_graze_another_engine_claims_makes_no_leak():
    rs = ray_set([GRAZE, toward_blade()])
    grazer = answers(rs, [BLADE_ID, BLADE_ID])   # embreex's answers
    exact = answers(rs, [GROUND_ID, BLADE_ID])   # sightline's
    nearest = oracle.nearest_hit(V, T, rs, [grazer.prim, exact.prim])
    assert abs(nearest[0] - 3.2399603467) < 1e-6 and abs(nearest[1] - exact.t[1]) < 1e-6
    for result in (grazer, exact):
        assert oracle.measure(V, T, rs, result, None, nearest)["leaks"] == 0


def test_passing_a_surface_exact_arithmetic_confirms_is_a_leak():
    rs = ray_set([GRAZE, toward_blade()])
    blade = answers(rs, [BLADE_ID, BLADE_ID])
    through = answers(rs, [GROUND_ID, GROUND_ID])  # the second ray goes through the blade
    nearest = oracle.nearest_hit(V, T, rs, [blade.prim, through.prim])
    assert oracle.measure(V, T, rs, through, None, nearest)["leaks"] == 1
    missed = answers(rs, [-1, -1])
    assert oracle.measure(V, T, rs, missed, None, oracle.nearest_hit(V, T, rs, [blade.prim, missed.prim]))["leaks"] == 1


def test_against_the_oracle_only_an_answer_beyond_its_nearest_hit_leaks():
    """The sweep's measure (no other engines): the oracle is sure of the ground on the graze ray
    and of the blade on the other; a hit nearer than the oracle's (a graze) is no leak, one behind
    it is."""
    rs = ray_set([GRAZE, toward_blade()])
    truth = answers(rs, [GROUND_ID, BLADE_ID])
    sure = oracle.CERTAIN | oracle.POSSIBLE
    verdict = oracle.Verdict(np.arange(2), truth.t.astype(np.float64), truth.prim, np.array([sure, sure], np.uint8))
    assert oracle.measure(V, T, rs, answers(rs, [BLADE_ID, BLADE_ID]), verdict, None)["leaks"] == 0
    assert oracle.measure(V, T, rs, truth, verdict, None)["leaks"] == 0
    assert oracle.measure(V, T, rs, answers(rs, [GROUND_ID, GROUND_ID]), verdict, None)["leaks"] == 1
