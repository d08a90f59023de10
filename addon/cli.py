# SPDX-License-Identifier: GPL-3.0-or-later
"""`blender --command sightline <bake|compare|cast> ...`: open a .blend, do the work, save,
print a summary, exit non-zero on failure. main(argv) is also callable from the bpy module."""
import argparse
import json
import os
import sys

import bpy

from .properties import EXACT_EDGES_COST

PROG = "blender --command sightline"


class CliError(Exception):
    pass


def _parser():
    p = argparse.ArgumentParser(prog=PROG, description="Sightline: exact light and camera visibility.")
    sub = p.add_subparsers(dest="command", metavar="{bake,compare,cast}")
    sub.required = True

    def common(sp):
        sp.add_argument("blend", help="the .blend file to open")
        sp.add_argument("--algorithm", choices=("TA_B", "TA_A"), default="TA_B", help="kd-tree traversal")
        sp.add_argument("--exact-edges", action="store_true",
                        help="decide hit or miss in exact arithmetic where float rounding could be wrong "
                             f"({EXACT_EDGES_COST})")

    b = sub.add_parser("bake", help="bake light and/or camera visibility into color attributes",
                       description="Bake visibility into color attributes of meshes and save the result.")
    common(b)
    b.add_argument("--output", "-o", required=True, help="where to save the baked .blend")
    b.add_argument("--light", action="store_true", help="bake light visibility (default: both)")
    b.add_argument("--camera", action="store_true", help="bake camera visibility (default: both)")
    b.add_argument("--objects", default="", help="comma-separated mesh names (default: every mesh)")
    b.add_argument("--samples", type=int, default=16, help="samples per light (default 16)")
    b.add_argument("--lights", choices=("ALL", "SELECTED"), default="ALL")
    b.add_argument("--domain", choices=("POINT", "CORNER"), default="POINT")
    b.add_argument("--offset", choices=("NORMAL", "EPSILON", "SKIP"), default="NORMAL")
    b.add_argument("--light-attribute", default="LightVisibility")
    b.add_argument("--camera-attribute", default="CameraVisibility")

    c = sub.add_parser("compare", help="cast the same rays with sightline and embreex",
                       description="Compare sightline with embreex on the scene's camera and light rays.")
    common(c)
    c.add_argument("--report", "-o", default="", help="write the JSON report here")
    c.add_argument("--samples", type=int, default=4, help="samples per light (default 4)")
    c.add_argument("--repeats", type=int, default=5, help="timing repeats, median taken (default 5)")
    c.add_argument("--max-disagreement", type=float, default=None,
                   help="exit 1 when the disagreement fraction is above this")

    k = sub.add_parser("cast", help="cast one camera ray per render pixel",
                       description="Cast camera rays: depth, object index and hit, saved as .exr or .npz.")
    common(k)
    k.add_argument("--output", "-o", required=True, help="image file (.exr or .npz)")
    return p


def _open(path):
    if not os.path.isfile(path):
        raise CliError(f"no such .blend file: {path}")
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path), load_ui=False)


def _call(op, **kwargs):
    """Run an operator and turn a refusal or failure into CliError with its reports."""
    if not op.poll():
        raise CliError(f"{op.idname_py()} cannot run here (check the scene: camera, selection, mode)")
    result = op(**kwargs)
    if "FINISHED" not in result:
        raise CliError(f"{op.idname_py()} did not finish; see the messages above")
    return result


def _select(names):
    view_layer = bpy.context.view_layer
    wanted = [n for n in names.split(",") if n] if names else None
    chosen = []
    for ob in view_layer.objects:
        ob.select_set(False)
    meshes = set()
    for ob in view_layer.objects:
        if ob.type == "MESH" and (wanted is None or ob.name in wanted):
            if wanted is None and ob.data.as_pointer() in meshes:
                print(f"sightline bake: {ob.name} shares its mesh with an object already baked; skipped")
                continue
            meshes.add(ob.data.as_pointer())
            ob.select_set(True)
            chosen.append(ob.name)
    if wanted:
        missing = sorted(set(wanted) - set(chosen))
        if missing:
            raise CliError(f"no mesh called {', '.join(missing)} in this view layer")
    if not chosen:
        raise CliError("no meshes to bake")
    view_layer.objects.active = bpy.data.objects[chosen[0]]
    return chosen


def _summary():
    s = bpy.context.scene.sightline
    return s.last_summary


def cmd_bake(args):
    _open(args.blend)
    both = not (args.light or args.camera)
    chosen = _select(args.objects)
    print(f"sightline bake: {len(chosen)} meshes")
    if args.light or both:
        _call(bpy.ops.sightline.bake_light_visibility, attribute=args.light_attribute, samples=args.samples,
              lights=args.lights, domain=args.domain, algorithm=args.algorithm, exact_edges=args.exact_edges,
              offset=args.offset)
        print(_summary())
    if args.camera or (both and bpy.context.scene.camera is not None):
        _call(bpy.ops.sightline.bake_camera_visibility, attribute=args.camera_attribute, domain=args.domain,
              algorithm=args.algorithm, exact_edges=args.exact_edges, offset=args.offset)
        print(_summary())
    out = os.path.abspath(args.output)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=out, copy=True)
    print(f"saved {out}")


def cmd_compare(args):
    _open(args.blend)
    report = args.report or os.path.join(bpy.app.tempdir or ".", "sightline-compare.json")
    _call(bpy.ops.sightline.compare_with_embree, report_path=os.path.abspath(report), samples=args.samples,
          repeats=args.repeats, algorithm=args.algorithm, exact_edges=args.exact_edges)
    print(_summary())
    with open(report) as f:
        data = json.load(f)
    if args.report:
        print(f"report {os.path.abspath(args.report)}")
    if args.max_disagreement is not None and data["disagreement_fraction"] > args.max_disagreement:
        raise CliError(f"disagreement {data['disagreement_fraction']:.3g} is above {args.max_disagreement:g}")


def cmd_cast(args):
    _open(args.blend)
    _call(bpy.ops.sightline.cast_camera_rays, image_path=os.path.abspath(args.output), algorithm=args.algorithm,
          exact_edges=args.exact_edges)
    print(_summary())


COMMANDS = {"bake": cmd_bake, "compare": cmd_compare, "cast": cmd_cast}


def main(argv):
    """Exit status: 0 done, 1 failed, 2 bad arguments (argparse's convention)."""
    try:
        args = _parser().parse_args(list(argv))
    except SystemExit as ex:  # --help (0) or a usage error (2)
        return int(ex.code or 0)
    try:
        COMMANDS[args.command](args)
    except (CliError, RuntimeError, ValueError, OSError) as ex:
        print(f"sightline {args.command}: error: {ex}", file=sys.stderr)
        return 1
    return 0


_handle = None


def register():
    global _handle
    _handle = bpy.utils.register_cli_command("sightline", main)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
