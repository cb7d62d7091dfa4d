# Blender playback of baked files: run as
#   blender --background --factory-startup --python blender_play.py -- MANIFEST OUT
# For each file of the manifest, import it with Blender's own glTF importer, set the scene
# to each requested time (frame = t * fps, with sub-frames), and write the world positions of
# the given glTF-local points of every named mesh object, converted back to glTF axes.
# The file's animation named `clip` is made the active action of every object it drives.
import json
import sys

import numpy

numpy.bool = bool  # Debian's numpy and Blender 3.4's importer
import bpy
from mathutils import Vector

argv = sys.argv[sys.argv.index("--") + 1:]
manifest = json.load(open(argv[0]))
results = []
for item in manifest:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=item["file"])
    # Blender makes the file's first animation the active action and keeps the others as
    # muted NLA tracks: make the bake's animation active, as a user picking it would.
    for obj in bpy.data.objects:
        ad = obj.animation_data
        if ad is None:
            continue
        ad.action = None
        for track in ad.nla_tracks:
            if track.name == item["clip"] and track.strips:
                ad.action = track.strips[0].action
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    objects = {}
    for name in item["points"]:
        obj = bpy.data.objects.get(name)
        if obj is None:
            raise SystemExit(f"{item['file']}: Blender has no object {name}")
        objects[name] = obj
    samples = []
    for t in item["times"]:
        frame = t * fps
        whole = int(frame // 1)
        scene.frame_set(whole, subframe=frame - whole)
        out = {}
        for name, pts in item["points"].items():
            m = objects[name].matrix_world
            placed = []
            for (x, y, z) in pts:
                # glTF (x, y, z) is Blender (x, -z, y).
                p = m @ Vector((x, -z, y))
                placed.append([p.x, p.z, -p.y])
            out[name] = placed
        samples.append(out)
    results.append({"file": item["file"], "fps": fps, "samples": samples})
json.dump(results, open(argv[1], "w"))
print(f"blender: {len(results)} files played")
