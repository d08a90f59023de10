"""The C ABI's structs: the header, the ctypes mirror and the compiled library agree, and a
change to a struct's layout comes with a new SL_ABI_VERSION.

exact_edges was appended to SlBuildOptions at ABI 5 without a new version (1ac95d2), so a
harness compiled against the older header passed a struct 4 bytes short: the library's
sl_build_options_default wrote past it, and sl_tree_build read whatever lay there as
exact_edges. These tests make that mistake fail here instead.
"""
import ctypes
import hashlib
import math
import re
from pathlib import Path

import numpy as np
import pytest

from sightline_kd import _abi

HEADER = Path(__file__).resolve().parents[2] / "native" / "include" / "sightline_kd.h"

# C type in the header -> ctypes type in the mirror.
C_TYPES = {"float": ctypes.c_float, "double": ctypes.c_double, "int32_t": ctypes.c_int32,
           "int64_t": ctypes.c_int64}
MIRRORS = {"SlBuildOptions": _abi.BuildOptionsC, "SlTreeStats": _abi.TreeStatsC, "SlProgress": _abi.ProgressC}

# The layout each ABI version was released with, as header_layout_fingerprint() gives it. A
# struct's change (a field added, removed, retyped or moved) changes the fingerprint: give the
# header and _abi.py a new SL_ABI_VERSION and add its fingerprint here.
FINGERPRINTS = {6: "de3be0a6874e078b"}


def header_text():
    # Comments go first: they hold words such as "float" that are not fields.
    text = HEADER.read_text()
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return re.sub(r"//[^\n]*", " ", text)


def header_abi_version():
    return int(re.search(r"#define\s+SL_ABI_VERSION\s+(\d+)", header_text()).group(1))


def header_fields(struct):
    """[(name, C type, array length or 0)] of `typedef struct struct { ... } struct;`."""
    body = re.search(r"typedef\s+struct\s+%s\s*\{(.*?)\}\s*%s\s*;" % (struct, struct), header_text(), re.S)
    assert body, f"{struct} not found in {HEADER}"
    fields = []
    for declaration in body.group(1).split(";"):
        declaration = declaration.strip()
        if not declaration:
            continue
        m = re.fullmatch(r"(\w+)\s+(\w+)\s*(?:\[(\d+)\])?", declaration)
        assert m, f"{struct}: cannot read the field declaration {declaration!r}"
        fields.append((m.group(2), m.group(1), int(m.group(3) or 0)))
    return fields


def header_layout_fingerprint():
    text = ";".join(f"{s}:" + ",".join(f"{t} {n}[{k}]" for n, t, k in header_fields(s)) for s in sorted(MIRRORS))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def sentinel_buffer(size):
    """`size` bytes for a struct, and 64 more past its end, all 0xA5."""
    return (ctypes.c_ubyte * (size + 64))(*([0xA5] * (size + 64)))


def build_tree(V, T, progress=None):
    """sl_tree_build through the mirror, default options; the handle of the tree."""
    lib = _abi.lib()
    options = _abi.BuildOptionsC()
    lib.sl_build_options_default(ctypes.byref(options))
    handle = ctypes.c_void_p()
    assert lib.sl_tree_build(V.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), len(V),
                             T.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)), len(T), ctypes.byref(options), progress,
                             ctypes.byref(handle)) == _abi.SL_OK
    return handle


def test_the_wrapper_expects_the_headers_abi_version():
    assert _abi.ABI_VERSION == header_abi_version()
    assert _abi.lib().sl_abi_version() == header_abi_version()


@pytest.mark.parametrize("struct", sorted(MIRRORS))
def test_the_ctypes_mirror_lists_the_headers_fields(struct):
    expected = []
    for name, c_type, length in header_fields(struct):
        assert c_type in C_TYPES, f"{struct}.{name}: no ctypes type for {c_type}"
        expected.append((name, C_TYPES[c_type] * length if length else C_TYPES[c_type]))
    mirrored = MIRRORS[struct]._fields_
    assert [n for n, _ in mirrored] == [n for n, _ in expected]
    for (name, mirror_type), (_, header_type) in zip(mirrored, expected):
        assert ctypes.sizeof(mirror_type) == ctypes.sizeof(header_type), name
        assert getattr(mirror_type, "_type_", mirror_type) == getattr(header_type, "_type_", header_type), name


def test_a_layout_change_comes_with_a_new_abi_version():
    version, fingerprint = header_abi_version(), header_layout_fingerprint()
    assert FINGERPRINTS.get(version) == fingerprint, (
        f"the C structs' layout is {fingerprint} at SL_ABI_VERSION {version}, which was released as "
        f"{FINGERPRINTS.get(version)}: a changed struct needs a new SL_ABI_VERSION (the header and "
        f"_abi.py), and its fingerprint in FINGERPRINTS")


def test_the_library_fills_exactly_the_mirrors_build_options():
    """sl_build_options_default on a buffer of sentinel bytes: it sets every field the mirror has
    (a field the library lacks would keep the sentinel) and nothing past the struct's end (a
    field the mirror lacks would be written there)."""
    size = ctypes.sizeof(_abi.BuildOptionsC)
    buffer = sentinel_buffer(size)
    _abi.lib().sl_build_options_default(ctypes.cast(buffer, ctypes.POINTER(_abi.BuildOptionsC)))
    assert bytes(buffer[size:]) == b"\xa5" * 64, "the library wrote past the mirror's SlBuildOptions"
    o = _abi.BuildOptionsC.from_buffer(buffer)
    defaults = {"traversal_cost": 1.0, "intersection_cost": 0.4, "leaf_cost": 1.0, "empty_bonus": 0.5,
                "max_leaf_size": 1, "max_depth": 0, "perfect_splits": 1, "threads": 0, "expected_rays": 0.0,
                "precise_t": 1, "duplicate_cost": 0.2, "exact_edges": 0}
    assert sorted(defaults) == sorted(n for n, _ in _abi.BuildOptionsC._fields_ if not n.startswith("ray_box"))
    for name, value in defaults.items():
        assert getattr(o, name) == pytest.approx(value, rel=1e-7), name
    assert list(o.ray_box_min) == [math.inf] * 3 and list(o.ray_box_max) == [-math.inf] * 3


def test_the_library_fills_exactly_the_mirrors_tree_stats():
    """sl_tree_stats on a buffer of sentinel bytes: nothing past the mirror's SlTreeStats, and
    fields that only the right layout puts in place."""
    lib = _abi.lib()
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0], [0, 0, 3]], np.float32)
    T = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3]], np.int32)
    handle = build_tree(V, T)
    try:
        size = ctypes.sizeof(_abi.TreeStatsC)
        buffer = sentinel_buffer(size)
        assert lib.sl_tree_stats(handle, ctypes.cast(buffer, ctypes.POINTER(_abi.TreeStatsC))) == _abi.SL_OK
        assert bytes(buffer[size:]) == b"\xa5" * 64, "the library wrote past the mirror's SlTreeStats"
        s = _abi.TreeStatsC.from_buffer(buffer)
        assert (s.triangles, s.degenerate_triangles, s.culled_triangles) == (3, 0, 0)
        assert s.nodes >= s.leaves >= 1 and 0 <= s.empty_leaves < s.leaves and s.triangle_refs >= 3
        assert s.bytes > 0 and s.build_seconds >= 0 and s.sah_cost > 0
        assert list(s.bounds_min) == [0, 0, 0] and list(s.bounds_max) == [1, 2, 3]
    finally:
        lib.sl_tree_release(handle)


def _progress_buffer(done, cancel):
    """A mirror SlProgress at the start of a buffer of sentinel bytes, its fields set through the
    mirror (reserved keeps the sentinel)."""
    size = ctypes.sizeof(_abi.ProgressC)
    buffer = sentinel_buffer(size)
    p = _abi.ProgressC.from_buffer(buffer)
    p.done, p.cancel = done, cancel
    return buffer, size, ctypes.cast(buffer, ctypes.POINTER(_abi.ProgressC))


def test_the_library_reads_and_writes_exactly_the_mirrors_progress():
    """SlProgress on sentinel bytes: the build and a batch add to `done` where the mirror reads
    it, read `cancel` where the mirror sets it, and write nothing else (reserved included)."""
    lib = _abi.lib()
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    T = np.array([[0, 1, 2]], np.int32)
    f32 = ctypes.POINTER(ctypes.c_float)
    buffer, size, progress = _progress_buffer(0, 0)
    handle = build_tree(V, T, progress)
    try:
        p = _abi.ProgressC.from_buffer(buffer)
        assert (p.done, p.cancel) == (1, 0), "the build's progress is one triangle done"
        untouched = _abi.ProgressC.reserved.offset  # reserved and what lies past the struct
        assert bytes(buffer[untouched:]) == b"\xa5" * (size + 64 - untouched), "the build wrote past done and cancel"

        n = 10
        O = np.tile(np.array([0.25, 0.25, -1.0], np.float32), (n, 1))
        D = np.tile(np.array([0.0, 0.0, 1.0], np.float32), (n, 1))
        tmin, tmax = np.zeros(1, np.float32), np.full(1, np.inf, np.float32)
        out = np.zeros(n, np.uint8)

        def occluded(progress):
            return lib.sl_occluded(handle, n, O.ctypes.data_as(f32), D.ctypes.data_as(f32), tmin.ctypes.data_as(f32), 0,
                                   tmax.ctypes.data_as(f32), 0, _abi.ALGORITHMS["ta_b"], 1,
                                   out.ctypes.data_as(ctypes.POINTER(ctypes.c_uint8)), progress)

        buffer, size, progress = _progress_buffer(5, 0)
        assert occluded(progress) == _abi.SL_OK and out.all()
        p = _abi.ProgressC.from_buffer(buffer)
        assert (p.done, p.cancel) == (5 + n, 0), "a batch adds its rays to done"
        assert bytes(buffer[untouched:]) == b"\xa5" * (size + 64 - untouched), "a batch wrote past done and cancel"

        buffer, size, progress = _progress_buffer(0, 1)
        out[:] = 0
        assert occluded(progress) == _abi.SL_ERROR_CANCELLED, "cancel set through the mirror stops the batch"
        assert _abi.ProgressC.from_buffer(buffer).done == 0
    finally:
        lib.sl_tree_release(handle)
