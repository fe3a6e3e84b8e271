"""Export the scene for the CLI; import a render as an image.  Neither touches the .blend."""
from __future__ import annotations

import os

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper


class TRACER_OT_export_scene(bpy.types.Operator, ExportHelper):
    """Write the evaluated scene as a tracer scene file (JSON + PLY meshes beside it)"""
    bl_idname = "export_scene.tracer"
    bl_label = "Export Tracer Scene"
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    animation: BoolProperty(
        name="Animation", default=False,
        description="One scene file per frame of the frame range, NAME_####.json, for "
                    "`tracer render NAME_####.json --frames A..B`")

    def execute(self, context):
        import tracer
        from tracer.cli import frame_path
        from .exporter import export_scene
        if not self.animation:
            scene, ctx = export_scene(context.evaluated_depsgraph_get())
            tracer.save_scene(scene, self.filepath)
            for w in ctx.warnings:
                self.report({"WARNING"}, w)
            self.report({"INFO"}, f"exported {len(scene.objects)} objects to {self.filepath}")
            return {"FINISHED"}
        sc = context.scene
        stem, ext = os.path.splitext(self.filepath)
        pattern = stem if "#" in os.path.basename(stem) else stem + "_####"
        current = (sc.frame_current, sc.frame_subframe)
        warned = set()
        try:
            for f in range(sc.frame_start, sc.frame_end + 1, sc.frame_step):
                sc.frame_set(f)
                scene, ctx = export_scene(context.evaluated_depsgraph_get())
                tracer.save_scene(scene, frame_path(pattern + ext, f))
                for w in ctx.warnings:
                    if w not in warned:
                        warned.add(w)
                        self.report({"WARNING"}, w)
        finally:
            sc.frame_set(current[0], subframe=current[1])   # the user's frame, as it was
        self.report({"INFO"}, f"exported frames {sc.frame_start}..{sc.frame_end} to {pattern}{ext}")
        return {"FINISHED"}


# the AOV files `tracer render -o OUT.exr --aov ...` writes beside the image, and their colour
# space in Blender: data (no view transform) except the albedo, a colour
AOV_SPACES = {"depth": "Non-Color", "normal": "Non-Color", "object": "Non-Color", "albedo": "Linear Rec.709",
              "error": "Non-Color"}


class TRACER_OT_import_render(bpy.types.Operator, ImportHelper):
    """Load a tracer render (EXR or PNG) as an image datablock, with the AOVs beside it"""
    bl_idname = "import_image.tracer_render"
    bl_label = "Import Tracer Render"
    filter_glob: StringProperty(default="*.exr;*.png", options={"HIDDEN"})
    aovs: BoolProperty(name="AOVs", default=True,
                       description="Also load the render's AOV files (NAME.depth.exr, NAME.normal.exr, ...) as "
                                   "data images")

    def execute(self, context):
        if not os.path.exists(self.filepath):
            self.report({"ERROR"}, f"{self.filepath}: file not found")
            return {"CANCELLED"}
        img = bpy.data.images.load(self.filepath, check_existing=True)
        # EXR: linear float; PNG: sRGB-encoded 8 bit (Blender's defaults for them, set explicitly)
        img.colorspace_settings.name = "Linear Rec.709" if img.is_float else "sRGB"
        loaded = [img.name]
        if self.aovs:
            stem = os.path.splitext(self.filepath)[0]
            for name, space in AOV_SPACES.items():
                path = f"{stem}.{name}.exr"
                if os.path.exists(path):
                    aov = bpy.data.images.load(path, check_existing=True)
                    aov.colorspace_settings.name = space
                    loaded.append(aov.name)
        self.report({"INFO"}, f"loaded {', '.join(loaded)} ({img.size[0]}x{img.size[1]})")
        return {"FINISHED"}
