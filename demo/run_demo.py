# SPDX-License-Identifier: GPL-3.0-or-later
"""`make demo`: generate the demo scene, install the built extension into a throwaway profile,
bake light and camera visibility, compare with embreex, save out/demo.blend and render
out/demo.png (light visibility) and out/demo_camera.png (camera visibility, seen from above).

    python demo/run_demo.py dist/sightline-<version>-linux_x64.zip out
"""
import json
import os
import platform
import shutil
import sys
import tempfile
import time

MAX_DISAGREEMENT = 1e-4


def main(zip_path, out_dir):
    profile = tempfile.mkdtemp(prefix="sightline-demo-profile-")
    os.environ["BLENDER_USER_RESOURCES"] = profile  # before bpy starts
    import bpy

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import panel_image
    import render
    import scene as demo_scene

    os.makedirs(out_dir, exist_ok=True)
    out = os.path.abspath(out_dir)
    print(f"machine: {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, bpy {bpy.app.version_string}")
    try:
        result = bpy.ops.extensions.package_install_files(filepath=os.path.abspath(zip_path), repo="user_default",
                                                          enable_on_install=True)
        if result != {"FINISHED"}:
            raise SystemExit(f"installing {zip_path} failed: {result}")
        print(f"installed {os.path.basename(zip_path)} into a throwaway profile")

        scene = demo_scene.build()
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "demo_scene.blend"), copy=True)
        tris = sum(len(o.data.loop_triangles) for o in scene.objects if o.type == "MESH")
        print(f"scene: {len(scene.objects)} objects, {tris} triangles in meshes (+ instances)")
        s = scene.sightline

        def run(label, op, **kwargs):
            start = time.perf_counter()
            if op(**kwargs) != {"FINISHED"}:
                raise SystemExit(f"{label} failed")
            wall = time.perf_counter() - start
            print(f"{label}: {wall:.2f} s wall; {s.last_summary}")

        run("bake light visibility", bpy.ops.sightline.bake_light_visibility, samples=16)
        run("bake camera visibility", bpy.ops.sightline.bake_camera_visibility)
        run("cast camera rays", bpy.ops.sightline.cast_camera_rays,
            image_path=os.path.join(out, "demo_camera_rays.npz"))
        report_path = os.path.join(out, "compare.json")
        run("compare with embreex", bpy.ops.sightline.compare_with_embree, report_path=report_path,
            samples=4, repeats=5)
        report = json.load(open(report_path))
        bpy.ops.sightline.show_attribute(attribute="LightVisibility")

        start = time.perf_counter()
        render.render_attribute(scene, "LightVisibility", os.path.join(out, "demo.png"), samples=8)
        render.render_attribute(scene, "CameraVisibility", os.path.join(out, "demo_camera.png"),
                                camera=bpy.data.objects["Overview"], samples=8, percentage=60)
        print(f"Cycles CPU renders: {time.perf_counter() - start:.1f} s -> {os.path.join(out_dir, 'demo.png')}, "
              f"{os.path.join(out_dir, 'demo_camera.png')}")
        render.show_attribute_materials("LightVisibility")
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "demo.blend"))
        print(f"saved {os.path.join(out_dir, 'demo.blend')}")
        panel_image.main(os.path.join(out, "demo.blend"), os.path.join(out, "panel.png"))

        frac = report["disagreement_fraction"]
        print(f"agreement with embreex: {report['disagreements']} of {report['rays']} rays differ "
              f"({frac:.2e}; camera {report['camera_disagreements']}/{report['camera_rays']}, "
              f"shadow {report['shadow_disagreements']}/{report['shadow_rays']}); "
              f"speed, 1 thread each: sightline {report['sightline_mrays_per_s']:.2f} Mrays/s, "
              f"embreex {report['embreex_mrays_per_s']:.2f} Mrays/s")
        if frac > MAX_DISAGREEMENT:
            print(f"FAIL: disagreement {frac:.2e} is above {MAX_DISAGREEMENT:g}")
            return 1
        return 0
    finally:
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
