"""Run inside Blender (headless): imports the BVH file that mocapd recorded with Blender's own
importer and checks it against mocapd's JSON lines of the same run (--filter off, so each BVH
frame is that line's pose): one frame per pose (the action's frame_range), and every joint's
rotation in the armature's space equal to the one the lines give (each joint's "q" composed down
its chain, joints absent from the lines at rest), within TOLERANCE_RAD.

usage: blender -b --factory-startup --python-exit-code 1 --python check_bvh_import.py -- BVH JSONL
"""
import builtins
import json
import math
import sys

import bpy
from bpy_extras.io_utils import axis_conversion

# BVH channels are written with 4 decimals of a degree (at most 8.7e-7 rad per angle) and the JSON
# lines with 6 digits; Blender then works in float32, Euler angles to matrices and back to the
# bone's own Euler angles, down chains of up to 12 joints, which adds ~1e-5 rad. 1e-4 rad leaves a
# margin over that and is still far below a wrong axis, order or sign (a degree is 1.7e-2 rad).
TOLERANCE_RAD = 1e-4

# Blender 3.4's importer opens the file with mode "rU", which Python 3.11 no longer accepts.
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", ""), *args, **kwargs)


builtins.open = _open_without_u


def multiply(a, b):
    """The product of quaternions (w, x, y, z), in double precision (mathutils works in float32)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def conjugate(q):
    return (q[0], -q[1], -q[2], -q[3])


def angle_between(a, b):
    """The rotation angle from a to b (rad), by atan2 of the difference's vector part and w: an
    arccos of w alone cannot resolve below ~1e-3 rad in float32, nor well in double."""
    d = multiply(conjugate(a), b)
    return 2 * math.atan2(math.sqrt(d[1] ** 2 + d[2] ** 2 + d[3] ** 2), abs(d[0]))


def main():
    bvh_path, jsonl_path = sys.argv[sys.argv.index("--") + 1:][:2]
    with _open(jsonl_path) as f:
        lines = [json.loads(line) for line in f if line.strip()]
    poses = [line for line in lines if line.get("status") == "ok"]
    if not poses or len(poses) != len(lines):
        raise SystemExit("check_bvh_import: expected a pose on every line, got %d of %d" % (len(poses), len(lines)))

    bpy.ops.import_anim.bvh(filepath=bvh_path, global_scale=0.01, rotate_mode="NATIVE", axis_forward="-Z",
                            axis_up="Y", use_fps_scale=False, update_scene_fps=False, update_scene_duration=True)
    armature = bpy.context.object
    action = armature.animation_data.action
    first, last = (int(round(v)) for v in action.frame_range)
    frames = last - first + 1
    print("check_bvh_import: %d bones, action frames %d..%d, %d pose lines" %
          (len(armature.pose.bones), first, last, len(poses)))
    if frames != len(poses):
        raise SystemExit("check_bvh_import: %d frames in the action, %d poses in the lines" % (frames, len(poses)))

    # The importer turns BVH's Y-up frame into Blender's: armature space = G · BVH space.
    g = tuple(axis_conversion(from_forward="-Z", from_up="Y").to_4x4().to_quaternion())
    worst_rad, worst_where = 0.0, ""
    turned = set()
    for i, pose in enumerate(poses):
        bpy.context.scene.frame_set(first + i)
        joints = {j["name"]: tuple(j["q"]) for j in pose["joints"]}
        world = {}
        for bone in armature.pose.bones:  # parents come first
            local = joints.get(bone.name, (1.0, 0.0, 0.0, 0.0))
            world[bone.name] = multiply(world[bone.parent.name], local) if bone.parent else local
            # The posed bone's rotation away from its rest, in the armature's space, back in BVH's.
            posed = tuple(bone.matrix.to_quaternion())
            rest = tuple(bone.bone.matrix_local.to_quaternion())
            got = multiply(multiply(conjugate(g), multiply(posed, conjugate(rest))), g)
            angle = angle_between(got, world[bone.name])
            if angle > worst_rad:
                worst_rad, worst_where = angle, "%s at frame %d" % (bone.name, first + i)
            if angle_between((1.0, 0.0, 0.0, 0.0), world[bone.name]) > 1e-3:
                turned.add(bone.name)
    print("check_bvh_import: largest rotation difference %.3g rad (%s); %d joints turned by the poses" %
          (worst_rad, worst_where, len(turned)))
    if not turned:
        raise SystemExit("check_bvh_import: no joint moved, nothing was compared")
    if worst_rad > TOLERANCE_RAD:
        raise SystemExit("check_bvh_import: %s differs by %.3g rad (tolerance %g)" % (worst_where, worst_rad, TOLERANCE_RAD))
    print("check_bvh_import: ok")


main()
