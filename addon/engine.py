"""The render engine: F12 and Render Animation through the tracer, in-process.

render() exports the evaluated depsgraph (exporter.py), then renders in sample passes
(tracer.render with sample ranges, merged exactly), updating the Render Result after each
pass; the C core renders on its own threads and never touches bpy.  test_break() is
polled through the tracer's cancel callback (every 10 ms), so Esc stops a pass within a
fraction of a second.  Depth and normal AOVs arrive as the Depth and Normal passes when the
view layer asks for them.
"""
from __future__ import annotations

import numpy as np

import bpy


class TracerRenderEngine(bpy.types.RenderEngine):
    bl_idname = "TRACER"
    bl_label = "Tracer"
    bl_use_preview = False
    bl_use_postprocess = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", "COLOR")
        if renderlayer.use_pass_z:
            self.register_pass(scene, renderlayer, "Depth", 1, "Z", "VALUE")
        if renderlayer.use_pass_normal:
            self.register_pass(scene, renderlayer, "Normal", 3, "XYZ", "VECTOR")

    def render(self, depsgraph):
        import tracer
        from .exporter import export_scene
        scene, ctx = export_scene(depsgraph)
        for w in ctx.warnings:
            self.report({"WARNING"}, w)
        layer = depsgraph.view_layer_eval
        aovs = (["depth"] if layer.use_pass_z else []) + (["normal"] if layer.use_pass_normal else [])
        rs = scene.render
        w, h, spp = rs.width, rs.height, rs.spp
        settings = depsgraph.scene_eval.tracer
        compiled = tracer.compile_scene(scene)
        n_passes = max(1, min(settings.passes, spp))
        bounds = np.unique(np.linspace(0, spp, n_passes + 1).astype(int))
        result = self.begin_result(0, 0, w, h)
        merged = None
        try:
            for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
                base = k / (len(bounds) - 1)
                part = tracer.render(compiled, sample_range=(int(a), int(b)), aovs=aovs,
                                     progress=lambda f: self.update_progress(base + f / (len(bounds) - 1)),
                                     cancel=self.test_break)
                if part.cancelled:
                    break
                merged = part if merged is None else tracer.merge(merged, part)
                self._write(result, merged, w, h)
                self.update_result(result)
                self.update_stats("", f"Tracer | {scene.render.integrator} | {merged.samples}/{spp} samples")
        finally:
            self.end_result(result)

    @staticmethod
    def _write(result, r, w, h) -> None:
        layer = result.layers[0]
        rgba = np.ones((h, w, 4), np.float32)
        rgba[..., :3] = r.image
        # Blender's rows run bottom-up
        layer.passes["Combined"].rect.foreach_set(np.ascontiguousarray(rgba[::-1]).ravel())
        if "depth" in r.aovs and "Depth" in layer.passes:
            d = np.where(np.isfinite(r.aovs["depth"]), r.aovs["depth"], 1e10).astype(np.float32)
            layer.passes["Depth"].rect.foreach_set(np.ascontiguousarray(d[::-1]).ravel())
        if "normal" in r.aovs and "Normal" in layer.passes:
            layer.passes["Normal"].rect.foreach_set(np.ascontiguousarray(r.aovs["normal"][::-1]).ravel())
