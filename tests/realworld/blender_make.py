# Blender 3.4 script for the real-world suite (issue #11): makes four glTF inputs with
# Blender's own glTF exporter, so that the suite bakes what Blender users hand in.
#
#   blender --background --factory-startup --python blender_make.py -- TEAPOT_OBJ WORK
#
# writes
#   WORK/teapot.glb   the repository's OBJ teapot (six objects, two materials, a PNG texture)
#                     imported by Blender's OBJ importer and exported as GLB: the base mesh
#                     that gltfpack and glTF-Transform then quantize and compress;
#   WORK/skinned.glb  an armature `Armature` (moved and turned) with a chain of three bones
#                     `Lower` -> `Middle` -> `Upper`, and a tube `Tube` skinned to it through
#                     vertex groups that blend neighbouring bones (two influences per vertex
#                     across each joint); no animation;
#   WORK/morph.glb    a box `Blob` with two shape keys, `Bulge` (0.3) and `Lean` (0.6): the
#                     exporter writes them as morph targets with those default weights;
#   WORK/spinner.glb  a box `Spinner` turning twice a second about z (keyed linearly, 720
#                     degrees over frames 1 to 25) while it slides along x, exported sampled
#                     at every frame ("Always Sample Animations", 24 fps): 30 degrees between
#                     keys, where Blender's own nlerp of the keys departs from their slerp.
import math
import os
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
teapot_obj, work = argv[0], argv[1]


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def export(path, **extra):
    options = dict(export_format="GLB", export_yup=True, export_apply=False, export_animations=False)
    options.update(extra)
    bpy.ops.export_scene.gltf(filepath=path, **options)
    print(f"blender_make: wrote {path} ({os.path.getsize(path)} bytes)")


# --- teapot.glb ------------------------------------------------------------------------------
reset()
if hasattr(bpy.ops.wm, "obj_import"):
    bpy.ops.wm.obj_import(filepath=teapot_obj)
else:  # the legacy Python importer
    bpy.ops.import_scene.obj(filepath=teapot_obj)
export(os.path.join(work, "teapot.glb"))

# --- skinned.glb ------------------------------------------------------------------------------
reset()
scene = bpy.context.scene

# The armature object carries a transform of its own, so that a motion on the armature root
# and a whole-model motion both differ from a motion on a bone.
arm_data = bpy.data.armatures.new("Armature")
arm = bpy.data.objects.new("Armature", arm_data)
scene.collection.objects.link(arm)
arm.location = (0.5, 0.0, 0.0)
arm.rotation_euler = (0.0, 0.0, math.radians(30.0))
bpy.context.view_layer.objects.active = arm
arm.select_set(True)
bpy.ops.object.mode_set(mode="EDIT")
prev = None
names = ["Lower", "Middle", "Upper"]
for i, name in enumerate(names):
    b = arm_data.edit_bones.new(name)
    b.head = (0.0, 0.0, float(i))
    b.tail = (0.0, 0.0, float(i + 1))
    if prev is not None:
        b.parent = prev
        b.use_connect = True
    prev = b
bpy.ops.object.mode_set(mode="OBJECT")

# A tube along the chain: 12 rings of 16 vertices from z = 0 to z = 3, capped.
seg, rings, radius, height = 16, 13, 0.25, 3.0
verts, faces = [], []
for r in range(rings):
    z = height * r / (rings - 1)
    for s in range(seg):
        a = 2 * math.pi * s / seg
        verts.append((radius * math.cos(a), radius * math.sin(a), z))
for r in range(rings - 1):
    for s in range(seg):
        a, b = r * seg + s, r * seg + (s + 1) % seg
        faces.append((a, b, b + seg, a + seg))
faces.append(tuple(range(seg - 1, -1, -1)))
faces.append(tuple((rings - 1) * seg + s for s in range(seg)))
mesh = bpy.data.meshes.new("Tube")
mesh.from_pydata(verts, [], faces)
mesh.update()
tube = bpy.data.objects.new("Tube", mesh)
scene.collection.objects.link(tube)

# Vertex groups: each bone's weight is a hat function of the height around the bone's middle,
# so the vertices near a joint are shared by two bones.
groups = [tube.vertex_groups.new(name=n) for n in names]
for v in mesh.vertices:
    z = v.co.z
    ws = [max(0.0, 1.0 - abs(z - (i + 0.5))) for i in range(3)]
    if z < 0.5:
        ws = [1.0, 0.0, 0.0]
    if z > 2.5:
        ws = [0.0, 0.0, 1.0]
    total = sum(ws)
    for g, w in zip(groups, ws):
        if w > 0:
            g.add([v.index], w / total, "REPLACE")
mod = tube.modifiers.new("Armature", "ARMATURE")
mod.object = arm
tube.parent = arm
export(os.path.join(work, "skinned.glb"), export_skins=True)

# --- morph.glb --------------------------------------------------------------------------------
reset()
scene = bpy.context.scene
bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, 0.0))
blob = bpy.context.active_object
blob.name = "Blob"
blob.data.name = "Blob"
blob.location = (0.0, 0.0, 0.5)
basis = blob.shape_key_add(name="Basis")
bulge = blob.shape_key_add(name="Bulge", from_mix=False)
for i, v in enumerate(bulge.data):
    co = blob.data.vertices[i].co
    if co.z > 0:
        v.co = (co.x * 1.6, co.y * 1.6, co.z + 0.4)
lean = blob.shape_key_add(name="Lean", from_mix=False)
for i, v in enumerate(lean.data):
    co = blob.data.vertices[i].co
    v.co = (co.x + 0.8 * (co.z + 0.5), co.y, co.z)
bulge.value = 0.3
lean.value = 0.6
export(os.path.join(work, "morph.glb"), export_morph=True)

# --- spinner.glb ------------------------------------------------------------------------------
reset()
scene = bpy.context.scene
scene.render.fps = 24
scene.frame_start, scene.frame_end = 1, 25
bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, 0.0))
spinner = bpy.context.active_object
spinner.name = "Spinner"
spinner.data.name = "Spinner"
for frame, (x, angle) in ((1, (0.0, 0.0)), (25, (1.0, 4.0 * math.pi))):
    spinner.location = (x, 0.0, 0.5)
    spinner.rotation_euler = (0.0, 0.0, angle)
    spinner.keyframe_insert("location", frame=frame)
    spinner.keyframe_insert("rotation_euler", frame=frame)
for fcurve in spinner.animation_data.action.fcurves:
    for key in fcurve.keyframe_points:
        key.interpolation = "LINEAR"
spinner.animation_data.action.name = "Spin"
export(os.path.join(work, "spinner.glb"), export_animations=True, export_force_sampling=True,
       export_frame_step=1)
