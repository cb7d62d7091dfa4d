# An armature animation exported by Blender's glTF exporter, sampled at every frame (its
# default, "Always Sample Animations"), for the re-keying benchmark: a two-bone rig with a
# skinned tube, keyed at four poses over 2 s, exported at the frame rate given.
#   blender --background --factory-startup --python blender_anim.py -- OUT.glb FPS
import math
import sys

import bpy

out, fps = sys.argv[sys.argv.index("--") + 1], int(sys.argv[sys.argv.index("--") + 2])
bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
sc.render.fps = fps
sc.frame_start, sc.frame_end = 0, 2 * fps
bpy.ops.object.armature_add(enter_editmode=True, location=(0, 0, 0))
arm = bpy.context.object
arm.name = "Rig"
eb = arm.data.edit_bones
b1 = eb[0]
b1.name, b1.head, b1.tail = "Root", (0, 0, 0), (0, 0, 1)
b2 = eb.new("Tip")
b2.head, b2.tail, b2.parent = (0, 0, 1), (0, 0, 2), b1
bpy.ops.object.mode_set(mode="OBJECT")
bpy.ops.mesh.primitive_cylinder_add(vertices=12, depth=2, radius=0.2, location=(0, 0, 1))
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.subdivide(number_cuts=6)
bpy.ops.object.mode_set(mode="OBJECT")
cyl = bpy.context.object
cyl.name = "Tube"
cyl.select_set(True)
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
bpy.ops.object.parent_set(type="ARMATURE_AUTO")
bpy.ops.object.mode_set(mode="POSE")
for f, a, b in [(0, 0, 0), (2 * fps // 3, 40, -30), (4 * fps // 3, -25, 60), (2 * fps, 0, 0)]:
    sc.frame_set(f)
    pb = arm.pose.bones["Root"]
    pb.rotation_mode = "XYZ"
    pb.rotation_euler = (math.radians(a), 0, 0)
    pb.keyframe_insert("rotation_euler")
    pb.location = (0, a / 100, 0)
    pb.keyframe_insert("location")
    pt = arm.pose.bones["Tip"]
    pt.rotation_mode = "XYZ"
    pt.rotation_euler = (0, math.radians(b), 0)
    pt.keyframe_insert("rotation_euler")
bpy.ops.object.mode_set(mode="OBJECT")
bpy.ops.export_scene.gltf(filepath=out, export_format="GLB", export_animations=True)
print(f"blender_anim: wrote {out} at {fps} fps")
