# The Blender add-on (blender/ratmotion_addon.py) driven headless: run as
#   blender --background --factory-startup --python blender_addon.py -- RATMOTION ADDON WORK OUT
# Installs the add-on as a user would (Preferences > Add-ons > Install), builds a scene with an
# object and four empties, and checks:
# - "Bake": the imported action's poses at every frame and between its keys, against
#   `ratmotion frames` of the same motion written out by hand from Blender's own matrices of
#   the empties, at the corners of the object's box, within the bake's tolerance; and that the
#   action has ratmotion's keys at ratmotion's times, not keys resampled at whole frames;
# - "Preview path": every point of `ratmotion frames` at times off the curve's samples lies on
#   the curve (within the sag of its chords);
# - a zero weight: the operator is cancelled, the message says why, and nothing changes;
# - "interpolate" with times: the baked action passes through each empty (Blender's own
#   matrix) at its time; and so for the object parented (with a parent inverse) at 29.97 fps.
# Writes OUT (JSON: the figures) and WORK/blender_addon.svg (the curve through the empties, seen
# from above); exits non-zero when a check fails.
import json
import math
import os
import subprocess
import sys

import numpy

numpy.bool = bool  # Debian's numpy and Blender 3.4's glTF add-on
import bpy
from mathutils import Matrix, Vector

argv = sys.argv[sys.argv.index("--") + 1:]
binary, addon, work, out_path = argv
BLENDER_TO_GLTF = Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))
failures = []
figures = {}


def check(ok, what):
    if not ok:
        failures.append(what)
        print(f"FAILED: {what}", flush=True)


bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.preferences.addon_install(filepath=addon, overwrite=True)
bpy.ops.preferences.addon_enable(module="ratmotion_addon")
bpy.context.preferences.addons["ratmotion_addon"].preferences.binary = binary

scene = bpy.context.scene
scene.render.fps = 24
bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0, 0, 0))
obj = bpy.context.active_object
obj.name = "Mover"
placements = [
    ((0.0, 0.0, 0.0), (0, 0, 0)),
    ((1.5, 2.0, 0.5), (30, 0, 45)),
    ((3.0, -0.5, 1.5), (0, 60, 120)),
    ((4.5, 1.0, 0.0), (10, -20, 200)),
]
empties = []
for i, (loc, rot) in enumerate(placements):
    e = bpy.data.objects.new(f"Key{i}", None)
    e.location = loc
    e.rotation_euler = [math.radians(a) for a in rot]
    scene.collection.objects.link(e)
    empties.append(e)
bpy.context.view_layer.update()

s = obj.ratmotion
s.kind = "bezier"
s.duration = 2.0
s.tolerance = 1e-3
for e, (w, w0) in zip(empties, [(1, 0), (2, 0.3), (1, -0.2), (1, 0)]):
    p = s.poses.add()
    p.empty = e
    p.weight = w
    p.dual = w0


def hand_spec(path):
    """The motion with every empty's Blender world matrix written out in glTF axes."""
    poses = []
    for p in s.poses:
        m = BLENDER_TO_GLTF @ p.empty.matrix_world @ BLENDER_TO_GLTF.inverted()
        t, q, _ = m.decompose()
        poses.append({"translation": list(t), "rotation": {"quaternion": [q.x, q.y, q.z, q.w]},
                      "weight": [p.weight, p.dual]})
    with open(path, "w") as f:
        json.dump({"kind": "bezier", "duration": s.duration, "poses": poses}, f)


def exact(times):
    """`ratmotion frames --at` of the hand-written spec: 4x4 matrices in glTF axes."""
    spec = os.path.join(work, "addon_hand.json")
    hand_spec(spec)
    at = os.path.join(work, "addon_times.json")
    with open(at, "w") as f:
        json.dump(times, f)
    r = subprocess.run([binary, "frames", "--motion", spec, "--at", at, "-o", "-"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"ratmotion frames: {r.stderr}")
    return [Matrix([f["matrix"][4 * c:4 * c + 4] for c in range(4)]).transposed()
            for f in json.loads(r.stdout)["motions"][0]["frames"]]


def operate(op):
    """Runs an operator on the object; in the background an ERROR report raises, as the
    report area shows it: that is a cancelled run."""
    with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
        try:
            return op()
        except RuntimeError as e:
            figures.setdefault("reports", []).append(str(e))
            return {"CANCELLED"}


# --- Preview path ------------------------------------------------------------------------------
r = operate(bpy.ops.ratmotion.preview)
check(r == {"FINISHED"}, f"preview returned {r}: {s.last_error}")
curve = bpy.data.objects.get("Mover ratmotion path")
check(curve is not None, "no preview curve object")
if curve is not None:
    pts = [Vector(p.co[:3]) for p in curve.data.splines[0].points]
    times = [0.0137 + 1.973 * k / 37 for k in range(38)]
    worst = 0.0
    for m in exact(times):
        x = BLENDER_TO_GLTF.inverted() @ m.translation
        d = min(((x - a) - (x - a).project(b - a)).length if (x - a).dot(b - a) >= 0 and (x - b).dot(a - b) >= 0
                else min((x - a).length, (x - b).length) for a, b in zip(pts, pts[1:]))
        worst = max(worst, d)
    figures["preview_points"] = len(pts)
    figures["preview_off_curve"] = worst
    check(worst < 1e-3, f"a trajectory point lies {worst:.3e} off the preview curve")
    # The README's picture: the curve and the empties from above (x right, y up).
    xs = [p.x for p in pts] + [e.location.x for e in empties]
    ys = [p.y for p in pts] + [e.location.y for e in empties]
    x0, x1, y0, y1 = min(xs) - 0.5, max(xs) + 0.5, min(ys) - 0.5, max(ys) + 0.5
    sc = 600 / max(x1 - x0, y1 - y0)
    P = lambda x, y: (f"{(x - x0) * sc:.1f}", f"{(y1 - y) * sc:.1f}")
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{(x1 - x0) * sc:.0f}" height="{(y1 - y0) * sc:.0f}" '
           'font-family="sans-serif" font-size="14"><rect width="100%" height="100%" fill="white"/>',
           '<polyline fill="none" stroke="#1f4e79" stroke-width="2.5" points="'
           + " ".join(",".join(P(p.x, p.y)) for p in pts) + '"/>']
    for e in empties:
        cx, cy = P(e.location.x, e.location.y)
        axis = e.matrix_world.to_3x3() @ Vector((0.4, 0, 0))
        ax, ay = P(e.location.x + axis.x, e.location.y + axis.y)
        svg.append(f'<line x1="{cx}" y1="{cy}" x2="{ax}" y2="{ay}" stroke="#c0392b" stroke-width="2"/>')
        svg.append(f'<circle cx="{cx}" cy="{cy}" r="6" fill="#d4a373" stroke="black"/>')
        svg.append(f'<text x="{float(cx) + 8}" y="{float(cy) - 8}">{e.name}</text>')
    svg.append("</svg>")
    with open(os.path.join(work, "blender_addon.svg"), "w") as f:
        f.write("\n".join(svg))

# --- Bake --------------------------------------------------------------------------------------
r = operate(bpy.ops.ratmotion.bake)
check(r == {"FINISHED"}, f"bake returned {r}: {s.last_error}")
action = obj.animation_data.action if obj.animation_data else None
check(action is not None, "no action on the object after the bake")
check(len(bpy.data.meshes) == 1 and len(bpy.data.objects) == 6,
      f"the bake left {len(bpy.data.objects)} objects and {len(bpy.data.meshes)} meshes (the import's copies)")
if action is not None:
    keys = sorted({round(k.co.x, 6) for fc in action.fcurves for k in fc.keyframe_points})
    fps = scene.render.fps / scene.render.fps_base
    frames_total = int(s.duration * fps)
    figures["keys"] = len(keys)
    figures["ratmotion_keys"] = s.keys
    check(len(keys) == s.keys, f"the action has {len(keys)} key frames, ratmotion placed {s.keys}")
    # ratmotion's keys, at its times: not resampled at whole frames.
    off_frame = sum(1 for k in keys if abs(k - round(k)) > 1e-3)
    figures["keys_between_frames"] = off_frame
    check(off_frame > len(keys) // 2, f"only {off_frame} of {len(keys)} keys fall between frames")
    # Every frame and the middle of every key interval (the importer puts time 0 at frame 0).
    frame_times = [f / fps for f in range(frames_total + 1)]
    mids = [0.5 * (a + b) / fps for a, b in zip(keys, keys[1:])]
    times = [t for t in frame_times + mids if t <= s.duration]
    want = exact(times)
    corners = [Vector((x, y, z)) for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (-0.25, 0.25)]
    worst = 0.0
    for t, m in zip(times, want):
        f = t * fps
        scene.frame_set(int(math.floor(f)), subframe=f - math.floor(f))
        played = BLENDER_TO_GLTF @ obj.matrix_world @ BLENDER_TO_GLTF.inverted()
        for c in corners:
            cg = BLENDER_TO_GLTF @ c
            worst = max(worst, (played @ cg - m @ cg).length)
    figures["bake_samples"] = len(times)
    figures["bake_worst"] = worst
    figures["tolerance"] = s.tolerance_used
    check(worst <= s.tolerance_used * (1 + 1e-6), f"the baked action departs {worst:.3e} > {s.tolerance_used:.3e}")

# --- A zero weight: refused, nothing changes ---------------------------------------------------
n_objects, n_actions = len(bpy.data.objects), len(bpy.data.actions)
before = action.name if action else None
s.poses[1].weight = 0.0
r = operate(bpy.ops.ratmotion.bake)
check(r == {"CANCELLED"}, f"a zero weight: bake returned {r}")
check("weight" in s.last_error and "w = 0" in s.last_error, f"a zero weight: the message is `{s.last_error}`")
check(any("w = 0" in m for m in figures.get("reports", [])), "a zero weight: nothing in the report area")
check((len(bpy.data.objects), len(bpy.data.actions)) == (n_objects, n_actions), "a zero weight changed the file")
check((obj.animation_data.action.name if obj.animation_data and obj.animation_data.action else None) == before,
      "a zero weight changed the object's action")
figures["zero_weight_message"] = s.last_error

# --- interpolate: the baked action passes through each empty at its time ------------------------
s.poses[1].weight = 2.0
s.kind = "interpolate"
for p, t in zip(s.poses, [0.0, 0.6, 1.3, 2.0]):
    p.time = t
r = operate(bpy.ops.ratmotion.bake)
check(r == {"FINISHED"}, f"interpolate bake returned {r}: {s.last_error}")
worst = 0.0
fps = scene.render.fps / scene.render.fps_base
corners = [Vector((x, y, z)) for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (-0.25, 0.25)]
for p in s.poses:
    f = p.time * fps
    scene.frame_set(int(math.floor(f)), subframe=f - math.floor(f))
    for c in corners:
        worst = max(worst, (obj.matrix_world @ c - p.empty.matrix_world @ c).length)
figures["interpolate_keys"] = s.keys
figures["interpolate_at_empties"] = worst
check(worst <= s.tolerance_used * (1 + 1e-6), f"interpolate: {worst:.3e} from the empties at their times")

# --- a parented object (a parent inverse, as Ctrl+P keeps one) at 29.97 fps --------------------
scene.render.fps, scene.render.fps_base = 30, 1.001
rig = bpy.data.objects.new("Rig", None)
scene.collection.objects.link(rig)
rig.location = (1.0, 2.0, 0.5)
rig.rotation_euler = (0, 0, math.radians(30))
bpy.context.view_layer.update()
obj.animation_data_clear()
obj.parent = rig
obj.matrix_parent_inverse = rig.matrix_world.inverted()
bpy.context.view_layer.update()
r = operate(bpy.ops.ratmotion.bake)
check(r == {"FINISHED"}, f"parented bake returned {r}: {s.last_error}")
fps = scene.render.fps / scene.render.fps_base
worst = 0.0
for p in s.poses:
    f = p.time * fps
    scene.frame_set(int(math.floor(f)), subframe=f - math.floor(f))
    for c in corners:
        worst = max(worst, (obj.matrix_world @ c - p.empty.matrix_world @ c).length)
figures["parented_at_empties"] = worst
check(worst <= s.tolerance_used * (1 + 1e-6), f"parented, 29.97 fps: {worst:.3e} from the empties at their times")

figures["failures"] = failures
with open(out_path, "w") as f:
    json.dump(figures, f, indent=2)
print(json.dumps(figures, indent=2))
sys.exit(1 if failures else 0)
