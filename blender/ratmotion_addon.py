# ratmotion for Blender: exact rational motions through empties, baked by ratmotion.
#
# Install: Edit > Preferences > Add-ons > Install..., pick this file, tick "Animation:
# ratmotion". The panel is in the Object properties of the object to move ("ratmotion"): a list
# of empties as control (or key) poses with real and dual weights, the motion kind, "Preview
# path" (the exact path of the object's origin as a curve object) and "Bake" (runs
# `ratmotion bake --player blender` on an export of the scene and puts the keys ratmotion placed
# on the object as its action). The ratmotion binary is found on PATH unless set in the add-on's
# preferences. Errors from ratmotion go to Blender's report area, and nothing is changed.

bl_info = {
    "name": "ratmotion",
    "author": "ratmotion",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Object > ratmotion",
    "description": "Exact rational rigid-body motions through empties, baked by ratmotion",
    "category": "Animation",
}

import json
import os
import shutil
import subprocess
import tempfile

import bpy
from mathutils import Matrix, Quaternion, Vector

# glTF is Y-up, Blender Z-up: the exporter maps Blender (x, y, z) to glTF (x, z, -y).
GLTF_TO_BLENDER = Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))


def _binary(context):
    prefs = context.preferences.addons.get(__name__)
    path = prefs.preferences.binary if prefs else ""
    return path or shutil.which("ratmotion") or "ratmotion"


class RatmotionPreferences(bpy.types.AddonPreferences):
    bl_idname = __name__
    binary: bpy.props.StringProperty(
        name="ratmotion binary",
        description="Path to the ratmotion executable (empty: found on PATH)",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        self.layout.prop(self, "binary")


def _is_empty(self, obj):
    return obj.type == "EMPTY"


class RatmotionPose(bpy.types.PropertyGroup):
    empty: bpy.props.PointerProperty(name="Empty", type=bpy.types.Object, poll=_is_empty)
    weight: bpy.props.FloatProperty(name="Weight", description="Real weight w", default=1.0)
    dual: bpy.props.FloatProperty(name="Dual", description="Dual weight w0 (a length)", default=0.0)
    time: bpy.props.FloatProperty(name="Time", description="Seconds (interpolate)", default=0.0, min=0.0)


class RatmotionSettings(bpy.types.PropertyGroup):
    poses: bpy.props.CollectionProperty(type=RatmotionPose)
    index: bpy.props.IntProperty(default=0)
    kind: bpy.props.EnumProperty(
        name="Kind",
        items=[
            ("bezier", "Bézier", "A rational Bézier motion through its end poses"),
            ("bspline", "B-spline", "A rational B-spline motion"),
            ("interpolate", "Interpolate", "A C2 spline through the poses at their times"),
        ],
        default="bezier",
    )
    duration: bpy.props.FloatProperty(name="Duration", description="Seconds (Bézier, B-spline)", default=2.0, min=1e-3)
    degree: bpy.props.IntProperty(name="Degree", description="B-spline and interpolate", default=3, min=1, max=7)
    tolerance: bpy.props.FloatProperty(
        name="Tolerance", description="Scene units; 0: ratmotion's default", default=0.0, min=0.0, precision=6
    )
    last_error: bpy.props.StringProperty(name="Last error", default="")
    keys: bpy.props.IntProperty(name="Keys of the last bake", default=0)
    tolerance_used: bpy.props.FloatProperty(name="Tolerance of the last bake", default=0.0)


def spec_of(obj):
    """The motion spec of `obj`'s settings: its node poses read off the exported scene."""
    s = obj.ratmotion
    poses = []
    for i, p in enumerate(s.poses):
        if p.empty is None:
            raise ValueError(f"pose {i + 1} has no empty")
        pose = {"node": p.empty.name, "weight": [p.weight, p.dual]}
        if s.kind == "interpolate":
            pose["time"] = p.time
        poses.append(pose)
    spec = {"name": obj.name, "target": obj.name, "kind": s.kind, "poses": poses}
    if s.kind != "interpolate":
        spec["duration"] = s.duration
    if s.kind != "bezier":
        spec["degree"] = min(s.degree, max(1, len(poses) - 1))
    return spec


def _run(context, args):
    """Runs ratmotion; returns its standard output, or raises RuntimeError with its message."""
    try:
        r = subprocess.run([_binary(context), *args], capture_output=True, text=True)
    except OSError as e:
        raise RuntimeError(f"cannot run ratmotion ({_binary(context)}): {e}")
    if r.returncode != 0:
        msg = (r.stderr or r.stdout).strip().splitlines()
        first = msg[0] if msg else f"ratmotion exited {r.returncode}"
        raise RuntimeError(first.removeprefix("ratmotion: error: "))
    return r.stdout


def _export(context, folder, obj):
    """Exports the scene as glTF (Y up) and writes the spec beside it; returns both paths."""
    glb = os.path.join(folder, "scene.glb")
    bpy.ops.export_scene.gltf(filepath=glb, export_format="GLB", use_selection=False, export_animations=False)
    spec = os.path.join(folder, "ratmotion.json")
    with open(spec, "w") as f:
        json.dump(spec_of(obj), f, indent=2)
    return glb, spec


class _WithMotion:
    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and len(obj.ratmotion.poses) >= 2

    def fail(self, obj, message):
        obj.ratmotion.last_error = message
        self.report({"ERROR"}, f"ratmotion: {message}")
        return {"CANCELLED"}


class RATMOTION_OT_preview(_WithMotion, bpy.types.Operator):
    """Draw the exact path of the object's origin as a curve object"""

    bl_idname = "ratmotion.preview"
    bl_label = "Preview path"
    bl_options = {"REGISTER", "UNDO"}

    samples: bpy.props.IntProperty(name="Samples per second", default=120, min=2)

    def execute(self, context):
        obj = context.object
        with tempfile.TemporaryDirectory() as folder:
            try:
                glb, spec = _export(context, folder, obj)
                out = _run(context, ["frames", "--motion", spec, "--scene", glb, "--fps", str(self.samples), "-o", "-"])
            except (RuntimeError, ValueError) as e:
                return self.fail(obj, str(e))
        frames = json.loads(out)["motions"][0]["frames"]
        # The poses are in the frame of the object's parent, in glTF axes.
        parent = obj.parent.matrix_world if obj.parent else Matrix.Identity(4)
        points = [parent @ (GLTF_TO_BLENDER @ Vector(f["translation"])) for f in frames]
        name = f"{obj.name} ratmotion path"
        old = bpy.data.objects.get(name)
        if old is not None:
            bpy.data.objects.remove(old)
        curve = bpy.data.curves.new(name, "CURVE")
        curve.dimensions = "3D"
        spline = curve.splines.new("POLY")
        spline.points.add(len(points) - 1)
        for p, v in zip(spline.points, points):
            p.co = (v.x, v.y, v.z, 1.0)
        path = bpy.data.objects.new(name, curve)
        context.scene.collection.objects.link(path)
        obj.ratmotion.last_error = ""
        self.report({"INFO"}, f"ratmotion: path of {len(points)} points")
        return {"FINISHED"}


class RATMOTION_OT_bake(_WithMotion, bpy.types.Operator):
    """Bake the motion with ratmotion and put its keys on the object as its action"""

    bl_idname = "ratmotion.bake"
    bl_label = "Bake"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = context.object
        s = obj.ratmotion
        with tempfile.TemporaryDirectory() as folder:
            try:
                glb, spec = _export(context, folder, obj)
                out = os.path.join(folder, "baked.glb")
                args = ["bake", glb, "--motion", spec, "-o", out, "--player", "blender", "--json"]
                if s.tolerance > 0:
                    args += ["--tolerance", repr(s.tolerance)]
                report = json.loads(_run(context, args))
            except (RuntimeError, ValueError) as e:
                return self.fail(obj, str(e))
            before = set(bpy.data.objects)
            actions = set(bpy.data.actions)
            kinds = ("meshes", "materials", "images", "textures", "cameras", "lights", "armatures",
                     "node_groups", "curves", "collections")
            data = {k: set(getattr(bpy.data, k)) for k in kinds}
            selected = list(context.selected_objects)
            active = context.view_layer.objects.active
            try:
                bpy.ops.import_scene.gltf(filepath=out)
                error = None
            except RuntimeError as e:
                error = f"importing the bake: {e}"
            added = [o for o in bpy.data.objects if o not in before]
            baked = None
            for o in added:
                ad = o.animation_data
                if o.name.split(".")[0] == obj.name.split(".")[0] and ad is not None:
                    for track in ad.nla_tracks:
                        for strip in track.strips:
                            if strip.action is not None and strip.action.name.startswith("ratmotion"):
                                baked = strip.action
                    if baked is None and ad.action is not None:
                        baked = ad.action
            for o in added:
                bpy.data.objects.remove(o)
            for a in set(bpy.data.actions) - actions:
                if a is not baked:
                    bpy.data.actions.remove(a)
            # The import's copies of the scene's data go with its objects.
            for k, had in data.items():
                coll = getattr(bpy.data, k)
                for d in set(coll) - had:
                    coll.remove(d)
            for o in bpy.context.view_layer.objects:
                o.select_set(o in selected)
            context.view_layer.objects.active = active
            if error is not None:
                if baked is not None:
                    bpy.data.actions.remove(baked)
                return self.fail(obj, error)
            if baked is None:
                return self.fail(obj, "the baked file has no action for this object")
        # Blender's importer puts a key at time * fps, whatever the frame rate base (29.97 is
        # 30 / 1.001): the keys are moved to time * fps / fps_base.
        base = context.scene.render.fps_base
        if base != 1.0:
            for fc in baked.fcurves:
                for k in fc.keyframe_points:
                    for co in (k.co, k.handle_left, k.handle_right):
                        co.x /= base
        baked.name = f"{obj.name} ratmotion"
        # The keys are the object's transform in its parent's frame, as glTF has it: a parent
        # inverse (Ctrl+P keeps one) would move them, so it goes, the object staying in place.
        if obj.parent is not None:
            world = obj.matrix_world.copy()
            obj.matrix_parent_inverse = Matrix.Identity(4)
            obj.matrix_world = world
        obj.rotation_mode = "QUATERNION"
        obj.animation_data_create()
        obj.animation_data.action = baked
        s.last_error = ""
        s.keys = report["channels"][0]["keys"]
        s.tolerance_used = report["tolerance"]
        self.report({"INFO"}, f"ratmotion: baked, {s.keys} keys per channel within {s.tolerance_used:.3g}")
        return {"FINISHED"}


class RATMOTION_OT_add_pose(bpy.types.Operator):
    """Add the selected empties (or an empty slot) as poses"""

    bl_idname = "ratmotion.add_pose"
    bl_label = "Add pose"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = context.object
        empties = [o for o in context.selected_objects if o.type == "EMPTY"]
        for e in empties or [None]:
            p = obj.ratmotion.poses.add()
            p.empty = e
            p.time = float(len(obj.ratmotion.poses) - 1)
        return {"FINISHED"}


class RATMOTION_OT_remove_pose(bpy.types.Operator):
    """Remove the pose selected in the list"""

    bl_idname = "ratmotion.remove_pose"
    bl_label = "Remove pose"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = context.object.ratmotion
        if 0 <= s.index < len(s.poses):
            s.poses.remove(s.index)
            s.index = max(0, s.index - 1)
        return {"FINISHED"}


class RATMOTION_UL_poses(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "empty", text="")
        row.prop(item, "weight", text="w")
        row.prop(item, "dual", text="w0")
        if data.kind == "interpolate":
            row.prop(item, "time", text="t")


class RATMOTION_PT_panel(bpy.types.Panel):
    bl_label = "ratmotion"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    def draw(self, context):
        s = context.object.ratmotion
        layout = self.layout
        layout.prop(s, "kind")
        row = layout.row()
        row.template_list("RATMOTION_UL_poses", "", s, "poses", s, "index")
        col = row.column(align=True)
        col.operator("ratmotion.add_pose", icon="ADD", text="")
        col.operator("ratmotion.remove_pose", icon="REMOVE", text="")
        if s.kind != "interpolate":
            layout.prop(s, "duration")
        if s.kind != "bezier":
            layout.prop(s, "degree")
        layout.prop(s, "tolerance")
        row = layout.row()
        row.operator("ratmotion.preview", icon="CURVE_PATH")
        row.operator("ratmotion.bake", icon="ACTION")
        if s.last_error:
            layout.label(text=s.last_error, icon="ERROR")


classes = (
    RatmotionPreferences,
    RatmotionPose,
    RatmotionSettings,
    RATMOTION_OT_preview,
    RATMOTION_OT_bake,
    RATMOTION_OT_add_pose,
    RATMOTION_OT_remove_pose,
    RATMOTION_UL_poses,
    RATMOTION_PT_panel,
)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Object.ratmotion = bpy.props.PointerProperty(type=RatmotionSettings)


def unregister():
    del bpy.types.Object.ratmotion
    for c in reversed(classes):
        bpy.utils.unregister_class(c)


if __name__ == "__main__":
    register()
