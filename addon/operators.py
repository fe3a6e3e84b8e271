"""Export the scene for the CLI; import a render as an image.  Neither touches the .blend."""
from __future__ import annotations

import os

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper


class TRACER_OT_export_scene(bpy.types.Operator, ExportHelper):
    """Write the evaluated scene as a tracer scene file (JSON + PLY meshes beside it)"""
    bl_idname = "export_scene.tracer"
    bl_label = "Export Tracer Scene"
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        import tracer
        from .exporter import export_scene
        scene, ctx = export_scene(context.evaluated_depsgraph_get())
        tracer.save_scene(scene, self.filepath)
        for w in ctx.warnings:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, f"exported {len(scene.objects)} objects to {self.filepath}")
        return {"FINISHED"}


class TRACER_OT_import_render(bpy.types.Operator, ImportHelper):
    """Load a tracer render (EXR or PNG) as an image datablock"""
    bl_idname = "import_image.tracer_render"
    bl_label = "Import Tracer Render"
    filter_glob: StringProperty(default="*.exr;*.png", options={"HIDDEN"})

    def execute(self, context):
        if not os.path.exists(self.filepath):
            self.report({"ERROR"}, f"{self.filepath}: file not found")
            return {"CANCELLED"}
        img = bpy.data.images.load(self.filepath, check_existing=True)
        self.report({"INFO"}, f"loaded {img.name} ({img.size[0]}x{img.size[1]})")
        return {"FINISHED"}
