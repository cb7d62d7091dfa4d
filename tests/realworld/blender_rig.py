# A deep character rig as Blender's glTF exporter writes it (issue #24): a 34-joint humanoid
# armature (hips, a 3-bone spine, neck and head; per side a clavicle, arm, forearm, hand and
# three 2-bone fingers; per leg a thigh, shin, foot and toe), the longest chain 10 animated
# joints deep (hips to a fingertip), with a rigidly skinned body (one box per bone), keyed at
# seven poses of a walk over 2 s with Blender's default Bezier easing, and exported with
# "Always Sample Animations" (every frame, every bone's translation, rotation and scale).
#
#   blender --background --factory-startup --python blender_rig.py -- OUT.glb FPS
import math
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
out, fps = argv[0], int(argv[1])
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps
scene.frame_start, scene.frame_end = 0, 2 * fps

arm_data = bpy.data.armatures.new("Skeleton")
arm = bpy.data.objects.new("Character", arm_data)
scene.collection.objects.link(arm)
bpy.context.view_layer.objects.active = arm
arm.select_set(True)
bpy.ops.object.mode_set(mode="EDIT")

# (name, parent, head, tail)
bones = [("Hips", None, (0, 0, 1.0), (0, 0, 1.15))]
spine = ["Spine1", "Spine2", "Spine3"]
z = 1.15
prev = "Hips"
for s in spine:
    bones.append((s, prev, (0, 0, z), (0, 0, z + 0.15)))
    prev, z = s, z + 0.15
bones.append(("Neck", "Spine3", (0, 0, z), (0, 0, z + 0.1)))
bones.append(("Head", "Neck", (0, 0, z + 0.1), (0, 0, z + 0.3)))
for side, sx in (("L", 1), ("R", -1)):
    top = z - 0.05
    bones.append((f"Clavicle.{side}", "Spine3", (0.05 * sx, 0, top), (0.18 * sx, 0, top)))
    bones.append((f"Arm.{side}", f"Clavicle.{side}", (0.18 * sx, 0, top), (0.45 * sx, 0, top)))
    bones.append((f"Forearm.{side}", f"Arm.{side}", (0.45 * sx, 0, top), (0.7 * sx, 0, top)))
    bones.append((f"Hand.{side}", f"Forearm.{side}", (0.7 * sx, 0, top), (0.8 * sx, 0, top)))
    for f, dy in (("Index", 0.03), ("Middle", 0.0), ("Ring", -0.03)):
        bones.append((f"{f}1.{side}", f"Hand.{side}", (0.8 * sx, dy, top), (0.85 * sx, dy, top)))
        bones.append((f"{f}2.{side}", f"{f}1.{side}", (0.85 * sx, dy, top), (0.9 * sx, dy, top)))
    bones.append((f"Thigh.{side}", "Hips", (0.1 * sx, 0, 1.0), (0.1 * sx, 0, 0.55)))
    bones.append((f"Shin.{side}", f"Thigh.{side}", (0.1 * sx, 0, 0.55), (0.1 * sx, 0, 0.1)))
    bones.append((f"Foot.{side}", f"Shin.{side}", (0.1 * sx, 0, 0.1), (0.1 * sx, -0.12, 0.03)))
    bones.append((f"Toe.{side}", f"Foot.{side}", (0.1 * sx, -0.12, 0.03), (0.1 * sx, -0.2, 0.03)))
for name, parent, head, tail in bones:
    b = arm_data.edit_bones.new(name)
    b.head, b.tail = head, tail
    if parent is not None:
        b.parent = arm_data.edit_bones[parent]
        b.use_connect = tuple(arm_data.edit_bones[parent].tail) == tuple(head)
bpy.ops.object.mode_set(mode="OBJECT")

# The body: a box around each bone, its vertices weighted wholly to that bone.
verts, faces, groups = [], [], []
for name, _, head, tail in bones:
    h, t = [float(c) for c in head], [float(c) for c in tail]
    lo = [min(a, b) - 0.03 for a, b in zip(h, t)]
    hi = [max(a, b) + 0.03 for a, b in zip(h, t)]
    base = len(verts)
    for i in range(8):
        verts.append((hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]))
    for f in ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)):
        faces.append(tuple(base + i for i in f))
    groups.append((name, list(range(base, base + 8))))
mesh = bpy.data.meshes.new("Body")
mesh.from_pydata(verts, [], faces)
body = bpy.data.objects.new("Body", mesh)
scene.collection.objects.link(body)
for name, idx in groups:
    g = body.vertex_groups.new(name=name)
    g.add(idx, 1.0, "REPLACE")
body.parent = arm
mod = body.modifiers.new("Armature", "ARMATURE")
mod.object = arm

# A walk: seven poses over 2 s, Blender's default Bezier keys between them.
bpy.context.view_layer.objects.active = arm
bpy.ops.object.mode_set(mode="POSE")
for pb in arm.pose.bones:
    pb.rotation_mode = "XYZ"
poses = 7
for k in range(poses):
    frame = round(k * 2 * fps / (poses - 1))
    scene.frame_set(frame)
    ph = 2 * math.pi * k / (poses - 1)
    s, c = math.sin(ph), math.cos(ph)
    deg = math.radians
    hips = arm.pose.bones["Hips"]
    hips.location = (0.05 * s, 0.03 * abs(c), -0.3 * k / (poses - 1))
    hips.rotation_euler = (deg(4 * c), deg(6 * s), deg(8 * s))
    hips.keyframe_insert("location")
    values = {
        "Spine1": (3 * s, 0, -3 * s), "Spine2": (2 * c, 2 * s, -3 * s), "Spine3": (2 * s, 0, -2 * s),
        "Neck": (-4 * c, 5 * s, 0), "Head": (6 * s, -8 * c, 3 * s),
    }
    for side, sx in (("L", 1), ("R", -1)):
        sw = s * sx
        values[f"Clavicle.{side}"] = (0, 4 * sw, 3 * c)
        values[f"Arm.{side}"] = (25 * sw, 10 * c, 60 * sx)
        values[f"Forearm.{side}"] = (0, 0, 20 + 15 * sw)
        values[f"Hand.{side}"] = (10 * c, 15 * sw, 5)
        for f, ph2 in (("Index", 0.0), ("Middle", 0.6), ("Ring", 1.2)):
            curl = 20 + 25 * math.sin(ph + ph2)
            values[f"{f}1.{side}"] = (curl, 0, 0)
            values[f"{f}2.{side}"] = (curl * 0.8, 0, 0)
        values[f"Thigh.{side}"] = (30 * sw, 0, 2 * c)
        values[f"Shin.{side}"] = (-35 * max(0.0, -sw) - 5, 0, 0)
        values[f"Foot.{side}"] = (15 * sw, 0, 0)
        values[f"Toe.{side}"] = (10 * max(0.0, sw), 0, 0)
    for name, (a, b, g) in values.items():
        pb = arm.pose.bones[name]
        pb.rotation_euler = (deg(a), deg(b), deg(g))
        pb.keyframe_insert("rotation_euler")
    hips.keyframe_insert("rotation_euler")
bpy.ops.object.mode_set(mode="OBJECT")
bpy.ops.export_scene.gltf(
    filepath=out, export_format="GLB", export_animations=True, export_force_sampling=True,
    export_frame_step=1,
)
print(f"blender_rig: wrote {out} at {fps} fps ({len(bones)} joints)")
