# SPDX-License-Identifier: GPL-3.0-or-later
"""A large bake's time, and where it goes: the two bake operators of the built extension on a
grid of about 490k vertices under a subdivided monkey (63k triangles), lit by a point light with
a radius and an area light at the default 16 samples (8.35M shadow rays after the area light's
back side).

bench.bake times a 100k-vertex bake against Cycles; this one is for the add-on's own work on a
mesh large enough that its Python side (the rays, their offsets, the export) shows beside the
trace. It runs in its own process (Blender reads the profile location once, at start-up).

    python -m bench.bake_large [--subdivisions 700] [--samples 16] [--repeats 3] [--profile] [--zip dist/...zip]
"""
import argparse
import cProfile
import functools
import glob
import os
import pstats
import statistics
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def peak_gib():
    """This process's peak resident memory (Linux and macOS report ru_maxrss in KiB and bytes)."""
    import resource
    import sys
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (2 ** 30 if sys.platform == "darwin" else 2 ** 20)


def make_scene(subdivisions):
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=subdivisions, y_subdivisions=subdivisions, size=10.0)
    grid = bpy.context.active_object
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 1.5))
    levels = bpy.context.active_object.modifiers.new("subdivision", "SUBSURF")
    levels.levels = levels.render_levels = 3
    bpy.ops.object.light_add(type="POINT", location=(2.0, 2.0, 6.0))
    bpy.context.active_object.data.shadow_soft_size = 0.25
    bpy.ops.object.light_add(type="AREA", location=(-2.0, 1.0, 5.0))
    bpy.ops.object.camera_add(location=(0.0, -12.0, 6.0), rotation=(1.1, 0.0, 0.0))
    bpy.context.scene.camera = bpy.context.active_object
    for obj in bpy.context.scene.objects:
        obj.select_set(obj == grid)  # the grid receives; the monkey only casts shadows
    bpy.context.view_layer.objects.active = grid
    return grid


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subdivisions", type=int, default=700)
    ap.add_argument("--samples", type=int, default=16, help="samples per light of the light bake")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="cProfile one run of each operator")
    ap.add_argument("--zip", default=None)
    args = ap.parse_args()
    zips = [args.zip] if args.zip else sorted(glob.glob(os.path.join(ROOT, "dist", "sightline-*-linux_x64.zip")))
    if not zips:
        raise SystemExit("no dist/sightline-*-linux_x64.zip: run `make extension` first")
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="sightline-bake-large-")
    import bpy
    result = bpy.ops.extensions.package_install_files(filepath=os.path.abspath(zips[-1]), repo="user_default",
                                                      enable_on_install=True)
    if result != {"FINISHED"}:
        raise SystemExit(f"installing {zips[-1]} failed: {result}")
    grid = make_scene(args.subdivisions)
    print(f"bpy {bpy.app.version_string}, {len(grid.data.vertices)} receiver vertices, {os.cpu_count()} cores")
    light = functools.partial(bpy.ops.sightline.bake_light_visibility, samples=args.samples)
    for name, op in (("light", light), ("camera", bpy.ops.sightline.bake_camera_visibility)):
        seconds = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            if op() != {"FINISHED"}:
                raise SystemExit(f"the {name} bake failed")
            seconds.append(time.perf_counter() - start)
        print(f"{name} bake: median {statistics.median(seconds):.3f} s of {args.repeats} "
              f"({', '.join(f'{s:.3f}' for s in seconds)}); peak memory so far {peak_gib():.2f} GiB")
        if args.profile:
            profile = cProfile.Profile()
            profile.runcall(op)
            pstats.Stats(profile).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
