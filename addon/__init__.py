"""Blender extension: render with the tracer (F12, animation), export scenes for the CLI,
import renders as images.

Registration is cheap; the tracer is imported inside render() and the operators.
The exporter (exporter.py) is the only module that reads Blender data; it builds a
tracer.Scene (the format layer), which the engine renders in Blender's Python, through the
tracer CLI, or on a Dask cluster, as the add-on preferences (preferences.py) say.
"""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty, PointerProperty

from . import engine, operators, preferences


class TracerSceneSettings(bpy.types.PropertyGroup):
    integrator: EnumProperty(name="Integrator", default="auto",
                             items=[("auto", "Automatic", "Path tracing, as Cycles renders node materials; Whitted "
                                     "when a material uses the lecture's classic Phong panel (path tracing needs "
                                     "physically based materials)"),
                                    ("raycast", "Ray casting", "Eye rays and local shading, no shadows"),
                                    ("whitted", "Whitted", "Shadow rays, reflection and refraction"),
                                    ("path", "Path tracing", "Physically based, with next-event estimation")])
    spp: IntProperty(name="Samples", default=16, min=1, max=1 << 20, description="Samples per pixel")
    max_depth: IntProperty(name="Max Depth", default=8, min=0, max=1024,
                           description="Whitted and ray casting: recursive bounces (the path tracer takes Cycles' "
                                       "Light Paths settings)")
    min_contribution: FloatProperty(name="Min Contribution", default=1e-3, min=0.0, precision=4,
                                    description="Whitted: stop a ray branch once its weight is at most this")
    seed: IntProperty(name="Seed", default=0, min=0)
    passes: IntProperty(name="Progressive Passes", default=4, min=1, max=64,
                        description="Sample passes; the image updates after each")
    pixel_filter: EnumProperty(name="Pixel Filter", default="BLACKMAN_HARRIS",
                               items=[("BOX", "Box", "Each pixel averages its own area (one pixel wide)"),
                                      ("GAUSSIAN", "Gaussian", "Cycles' Gaussian of the width"),
                                      ("BLACKMAN_HARRIS", "Blackman-Harris",
                                       "Cycles' default: a Blackman-Harris window twice the width across")])
    filter_width: FloatProperty(name="Width", default=1.5, min=0.01, max=10.0, subtype="PIXEL",
                                description="The filter's width, as Cycles' Pixel Filter width")
    viewport_spp: IntProperty(name="Viewport Samples", default=64, min=1, max=1 << 16,
                              description="Samples per pixel of the Rendered viewport, rendered in passes of "
                                          "1, 1, 2, 4, ... after a first pass at a quarter of the resolution")
    use_viewport_denoising: BoolProperty(name="Denoise Viewport", default=False,
                                         description="Denoise the Rendered viewport with Intel Open Image Denoise "
                                                     "(needs pyoidn in Blender's Python)")
    use_denoising: BoolProperty(name="Denoise", default=True,
                                description="Denoise the final render with Intel Open Image Denoise, guided by "
                                            "the first hit's albedo and normal (as Cycles' F12 does by default)")


def _color(name, default, description):
    return FloatVectorProperty(name=name, subtype="COLOR", size=3, default=default, min=0.0, soft_max=1.0,
                               description=description)


class TracerMaterialSettings(bpy.types.PropertyGroup):
    """The lecture's classic model (the scene format's PhongMaterial), per material."""
    use_classic: BoolProperty(name="Classic (Phong)", default=False,
                              description="Shade with the lecture's ambient + diffuse + specular model, mirror "
                                          "reflection and refraction instead of the node tree (for the ray casting "
                                          "and Whitted integrators; path tracing needs a physically based material)")
    model: EnumProperty(name="Specular", default="phong",
                        items=[("phong", "Phong", "Specular lobe (r.v)^n"), ("blinn_phong", "Blinn-Phong", "(n.h)^n")])
    color: _color("Color", (0.8, 0.8, 0.8), "Base colour, weighted by ka and kd")
    ambient: FloatProperty(name="Ambient (ka)", default=0.1, min=0.0, soft_max=1.0)
    diffuse: FloatProperty(name="Diffuse (kd)", default=0.9, min=0.0, soft_max=1.0)
    specular: _color("Specular (ks)", (0.2, 0.2, 0.2), "Specular colour")
    shininess: FloatProperty(name="Shininess", default=32.0, min=0.0, soft_max=1000.0)
    reflectivity: _color("Reflection (kr)", (0.0, 0.0, 0.0), "Weight of the mirror-reflected ray")
    transmissivity: _color("Refraction (kt)", (0.0, 0.0, 0.0), "Weight of the refracted ray")
    ior: FloatProperty(name="IOR", default=1.5, min=1.0, soft_max=3.0)
    fresnel: EnumProperty(name="Fresnel", default="none",
                          items=[("none", "None", "kt as given"), ("schlick", "Schlick", "kt weighted by Schlick"),
                                 ("exact", "Exact", "kt weighted by the dielectric Fresnel term")])


class _TracerPanel:
    """A Properties-editor panel shown only when Tracer is the render engine."""
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    COMPAT_ENGINES = {engine.TracerRenderEngine.bl_idname}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


class TRACER_PT_material_classic(_TracerPanel, bpy.types.Panel):
    bl_label = "Tracer: Classic (Phong)"
    bl_context = "material"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and getattr(context, "material", None) is not None

    def draw_header(self, context):
        self.layout.prop(context.material.tracer, "use_classic", text="")

    def draw(self, context):
        m = context.material.tracer
        col = self.layout.column()
        col.active = m.use_classic
        for prop in ("model", "color", "ambient", "diffuse", "specular", "shininess", "reflectivity",
                     "transmissivity", "ior", "fresnel"):
            col.prop(m, prop)


class TRACER_PT_render(_TracerPanel, bpy.types.Panel):
    bl_label = "Tracer"
    bl_context = "render"

    def draw(self, context):
        s = context.scene.tracer
        col = self.layout.column()
        for prop in ("integrator", "spp", "viewport_spp", "seed", "passes", "use_denoising", "use_viewport_denoising",
                     "pixel_filter"):
            col.prop(s, prop)
        sub = col.column()
        sub.active = s.pixel_filter != "BOX"
        sub.prop(s, "filter_width")
        # the path tracer's bounces are Cycles' Light Paths panel's; these are Whitted's
        sub = col.column()
        sub.active = s.integrator in ("whitted", "raycast", "auto")
        sub.prop(s, "max_depth", text="Max Depth (Whitted)")
        sub.prop(s, "min_contribution")
        from .preferences import BackendError, choose
        try:
            col.label(text="Renders " + choose(preferences.preferences()).describe(), icon="INFO")
        except BackendError as e:
            col.label(text=str(e), icon="ERROR")


# Blender's own panels shown under this engine: as Blender's RenderEngine template does, every
# panel compatible with BLENDER_RENDER (output, format, frame range, colour management, camera,
# object, custom properties, ...: about 300), Cycles' Light Paths bounces and clamping (the path
# tracer reads them: exporter.export_light_paths), and these from EEVEE's set, which show what the
# exporter reads (material slots and surface, light power, colour and radius, the world, depth of
# field, passes)
_COMPAT_PANELS = ["CYCLES_RENDER_PT_light_paths", "CYCLES_RENDER_PT_light_paths_max_bounces",
                  "CYCLES_RENDER_PT_light_paths_clamping", "RENDER_PT_format", "RENDER_PT_output", "DATA_PT_lens", "DATA_PT_camera_dof",
                  "DATA_PT_camera_dof_aperture", "DATA_PT_light", "DATA_PT_EEVEE_light", "NODE_DATA_PT_EEVEE_light",
                  "EEVEE_LIGHT_PT_light", "MATERIAL_PT_preview", "EEVEE_MATERIAL_PT_context_material",
                  "EEVEE_MATERIAL_PT_surface", "EEVEE_MATERIAL_PT_volume", "WORLD_PT_context_world",
                  "EEVEE_WORLD_PT_surface", "VIEWLAYER_PT_layer_passes"]
# BLENDER_RENDER panels that do not apply to this engine (Blender's template leaves out the filter)
_NOT_COMPAT = {"VIEWLAYER_PT_filter", "RENDER_PT_freestyle", "MATERIAL_PT_freestyle_line"}


_OWN_COPY: set = set()   # panels given a COMPAT_ENGINES of their own by register()


def compat_panels() -> list:
    """The panels the engine is added to (their COMPAT_ENGINES)."""
    out = {getattr(bpy.types, n, None) for n in _COMPAT_PANELS}
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is not None and "BLENDER_RENDER" in engines and panel.__name__ not in _NOT_COMPAT:
            out.add(panel)
    return sorted((p for p in out if p is not None and hasattr(p, "COMPAT_ENGINES")), key=lambda p: p.__name__)

_classes = (preferences.TracerPreferences, TracerSceneSettings, TracerMaterialSettings, engine.TracerRenderEngine,
            TRACER_PT_render, TRACER_PT_material_classic, operators.TRACER_OT_export_scene,
            operators.TRACER_OT_import_render)


def _menu_export(self, context):
    self.layout.operator(operators.TRACER_OT_export_scene.bl_idname, text="Tracer scene (.json)")


def _menu_import(self, context):
    self.layout.operator(operators.TRACER_OT_import_render.bl_idname, text="Tracer render (.exr/.png)")


def register() -> None:
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.tracer = PointerProperty(type=TracerSceneSettings)
    bpy.types.Material.tracer = PointerProperty(type=TracerMaterialSettings)
    for panel in compat_panels():
        if "COMPAT_ENGINES" not in panel.__dict__:
            # an inherited set (Cycles' panels share their base class's): a copy of its own, so
            # the engine joins this panel only
            panel.COMPAT_ENGINES = set(panel.COMPAT_ENGINES)
            _OWN_COPY.add(panel)
        panel.COMPAT_ENGINES.add(engine.TracerRenderEngine.bl_idname)
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister() -> None:
    engine.close_clients()
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for panel in compat_panels():
        panel.COMPAT_ENGINES.discard(engine.TracerRenderEngine.bl_idname)
        if panel in _OWN_COPY:
            del panel.COMPAT_ENGINES          # back to the inherited set
    _OWN_COPY.clear()
    del bpy.types.Scene.tracer
    del bpy.types.Material.tracer
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
