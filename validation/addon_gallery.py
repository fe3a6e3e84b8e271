"""The add-on's gallery: Blender material set-ups rendered by the tracer and by Cycles, side by side.

    python -m validation addon-gallery [--spp N] [--out docs]

Each set-up (Blender's factory scene as it is and with its cube made metal or glass, and a sphere
on a floor carrying one node set-up each) is built in Blender, exported by the add-on
(addon/exporter.py) and rendered by our path tracer, and rendered by Cycles (CPU, denoising and
adaptive sampling off, the same pixel filter and Light Paths), both at --spp samples.  Written:
docs/images/addon/NAME.png (ours | Cycles | |difference| x 4, sRGB) and docs/addon.json, from
which docs/addon.md's table is generated (markdown(); tests/test_docs_fresh.py checks the two
agree).  The same set-ups are tested, with their tolerances, in tests/test_addon.py.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
W, H = 160, 90


def _factory(kind: str):
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=False)
    bsdf = bpy.data.materials["Material"].node_tree.nodes["Principled BSDF"]
    if kind == "metal":
        bsdf.inputs["Metallic"].default_value = 1.0
    elif kind == "glass":
        bsdf.inputs["Transmission Weight"].default_value = 1.0
    return bpy.context.scene, "Cube"


def _sphere_scene():
    """A UV sphere on a 10 m floor (a default Principled), a 1000 W point light, a grey world."""
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=10)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(0, 0, 1))
    bpy.ops.object.shade_smooth()
    mat = bpy.data.materials.new("sphere")
    mat.use_nodes = True
    bpy.context.object.data.materials.append(mat)
    bpy.ops.object.light_add(type="POINT", location=(3, -3, 5))
    bpy.context.object.data.energy = 1000
    bpy.context.object.data.shadow_soft_size = 0
    bpy.ops.object.camera_add(location=(0, -8, 3))
    bpy.context.object.rotation_euler = (math.radians(75), 0, 0)
    sc.camera = bpy.context.object
    sc.world = bpy.data.worlds.new("grey")
    sc.world.color = (0.3, 0.3, 0.3)
    return sc, mat.node_tree


def _quads_image(tmp: str):
    import bpy
    rgba = np.zeros((8, 8, 4), np.float32)
    rgba[..., 3] = 1
    rgba[:4, :4, 0] = rgba[4:, 4:, 1] = rgba[:4, 4:, 2] = 0.9
    rgba[4:, :4, :3] = 0.3
    img = bpy.data.images.new("quads", 8, 8, alpha=True, float_buffer=True)
    img.pixels.foreach_set(rgba.ravel())
    path = os.path.join(tmp, "quads.exr")
    img.filepath_raw, img.file_format = path, "OPEN_EXR"
    img.save()
    return img


def _node_setup(kind: str, tmp: str):
    sc, tree = _sphere_scene()
    bsdf, out = tree.nodes["Principled BSDF"], tree.nodes["Material Output"]
    new, link = tree.nodes.new, tree.links.new
    if kind == "glossy":
        n = new("ShaderNodeBsdfGlossy")
        n.inputs["Color"].default_value, n.inputs["Roughness"].default_value = (0.9, 0.5, 0.2, 1), 0.45
        link(n.outputs[0], out.inputs["Surface"])
    elif kind == "glass_bsdf":
        n = new("ShaderNodeBsdfGlass")
        n.inputs["Color"].default_value, n.inputs["Roughness"].default_value = (0.7, 0.9, 0.8, 1), 0.5
        link(n.outputs[0], out.inputs["Surface"])
    elif kind == "transparent_mix":
        n, clear, diffuse = new("ShaderNodeMixShader"), new("ShaderNodeBsdfTransparent"), new("ShaderNodeBsdfDiffuse")
        n.inputs["Fac"].default_value = 0.7
        diffuse.inputs["Color"].default_value = (0.2, 0.6, 0.3, 1)
        link(clear.outputs[0], n.inputs[1])
        link(diffuse.outputs[0], n.inputs[2])
        link(n.outputs[0], out.inputs["Surface"])
    elif kind in ("image_ramp", "checker"):
        uv = new("ShaderNodeUVMap")
        if kind == "checker":
            tex = new("ShaderNodeTexChecker")
            tex.inputs["Scale"].default_value = 8.0
            link(uv.outputs["UV"], tex.inputs["Vector"])
            link(tex.outputs["Color"], bsdf.inputs["Base Color"])
        else:
            tex = new("ShaderNodeTexImage")
            tex.image, tex.interpolation = _quads_image(tmp), "Closest"
            mapping = new("ShaderNodeMapping")
            mapping.inputs["Scale"].default_value = (4.0, 2.0, 1.0)
            link(uv.outputs["UV"], mapping.inputs["Vector"])
            link(mapping.outputs["Vector"], tex.inputs["Vector"])
            bw, ramp = new("ShaderNodeRGBToBW"), new("ShaderNodeValToRGB")
            ramp.color_ramp.elements[0].color = (0.05, 0.05, 0.3, 1)
            ramp.color_ramp.elements[1].color = (1.0, 0.5, 0.1, 1)
            ramp.color_ramp.elements[1].position = 0.5
            link(tex.outputs["Color"], bw.inputs["Color"])
            link(bw.outputs["Val"], ramp.inputs["Fac"])
            link(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    elif kind == "coat":
        bsdf.inputs["Base Color"].default_value = (0.1, 0.2, 0.7, 1)
        bsdf.inputs["Coat Weight"].default_value = 1.0
        bsdf.inputs["Coat Roughness"].default_value = 0.1
    return sc, "Sphere"


def _light_setup(kind: str):
    """The sphere scene lit by a light with a radius near the sphere: a point light with Soft Falloff
    (Cycles' disk turned to each shading point), or a spot light with a radius."""
    import bpy
    sc, _ = _sphere_scene()
    light = [o for o in bpy.data.objects if o.type == "LIGHT"][0]
    light.location = (1.6, -1.4, 1.6)
    light.data.energy = 300
    if kind == "spot":
        light.data.type = "SPOT"
        light.rotation_euler = (math.radians(50), 0, math.radians(50))
        light.data.spot_size, light.data.spot_blend = math.radians(70), 0.4
    light.data.shadow_soft_size = 0.5
    light.data.use_soft_falloff = True
    return sc, "Sphere"


def _panorama_setup(kind: str):
    """The sphere scene through a panoramic camera of Blender's (Cycles' projection)."""
    import bpy
    sc, _ = _sphere_scene()
    cam = sc.camera
    cam.data.type, cam.data.panorama_type = "PANO", kind
    if kind == "FISHEYE_EQUISOLID":
        cam.data.fisheye_fov = math.radians(200)
    return sc, "Sphere"


SETUPS = {
    "factory": ("Blender's factory scene, its cube a default Principled BSDF", lambda tmp: _factory("default")),
    "factory_metal": ("the factory cube with Metallic 1", lambda tmp: _factory("metal")),
    "factory_glass": ("the factory cube with Transmission 1", lambda tmp: _factory("glass")),
    "coat": ("a Principled BSDF with a coat (weight 1, roughness 0.1)", lambda tmp: _node_setup("coat", tmp)),
    "glossy": ("a Glossy BSDF (Multiscatter GGX, roughness 0.45)", lambda tmp: _node_setup("glossy", tmp)),
    "glass_bsdf": ("a Glass BSDF (roughness 0.5, tinted)", lambda tmp: _node_setup("glass_bsdf", tmp)),
    "transparent_mix": ("a Mix Shader: 30 % Transparent BSDF, 70 % Diffuse BSDF",
                        lambda tmp: _node_setup("transparent_mix", tmp)),
    "checker": ("a Checker Texture on the UV map into the Base Color", lambda tmp: _node_setup("checker", tmp)),
    "soft_falloff": ("a point light of radius 0.5 m with Soft Falloff, 1 m from the sphere",
                     lambda tmp: _light_setup("point")),
    "spot_radius": ("a spot light of radius 0.5 m with Soft Falloff (70 degrees, blend 0.4)",
                    lambda tmp: _light_setup("spot")),
    "equirectangular": ("the sphere scene through an equirectangular panoramic camera",
                        lambda tmp: _panorama_setup("EQUIRECTANGULAR")),
    "fisheye": ("the sphere scene through a 200-degree equisolid fisheye", lambda tmp: _panorama_setup("FISHEYE_EQUISOLID")),
    "image_ramp": ("an Image Texture through a Mapping node, RGB to BW and a ColorRamp into the Base Color",
                   lambda tmp: _node_setup("image_ramp", tmp)),
}


def render_setup(name: str, spp: int, out_dir: str) -> dict:
    import bpy
    import tracer
    from addon.exporter import export_scene
    from . import cycles
    with tempfile.TemporaryDirectory() as tmp:
        sc, obj = SETUPS[name][1](tmp)
        cycles.configure(sc, W, H, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
        t0 = time.perf_counter()
        ref = cycles.render(sc, spp, seed=1)[0][..., :3]
        t_cycles = time.perf_counter() - t0
        import addon
        addon.register()
        try:
            sc.render.engine = "TRACER"
            scene, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
        finally:
            addon.unregister()
    t0 = time.perf_counter()
    r = tracer.render(scene, width=W, height=H, spp=spp, seed=1, aovs=("object",))
    t_ours = time.perf_counter() - t0
    ids = [i for i, o in enumerate(scene.objects) if o.name == obj]
    on = np.isin(r.aovs["object"], ids)
    strip = np.concatenate([r.image, ref, np.abs(r.image - ref) * 4], axis=1)
    os.makedirs(os.path.join(out_dir, "images", "addon"), exist_ok=True)
    tracer.write_png(os.path.join(out_dir, "images", "addon", f"{name}.png"), strip)
    return {"name": name, "what": SETUPS[name][0], "object": obj, "spp": spp,
            "object_ratio": float(r.image[on].mean() / ref[on].mean()),
            "image_ratio": float(r.image.mean() / ref.mean()),
            "warnings": list(ctx.warnings), "ours_s": t_ours, "cycles_s": t_cycles}


VIEWPORT_JSON = os.path.join(ROOT, "docs", "benchmarks", "viewport.json")


def markdown(doc: dict, viewport: dict | None = None) -> str:
    """The page: the gallery (doc), then the viewport bench's table (viewport, or the committed
    docs/benchmarks/viewport.json), the one `python -m validation bench blender` writes."""
    m = doc["machine"]
    if viewport is None and os.path.exists(VIEWPORT_JSON):
        with open(VIEWPORT_JSON) as f:
            viewport = json.load(f)
    lines = ["# The Blender add-on against Cycles", "",
             f"Generated by `python -m validation addon-gallery` (validation/addon_gallery.py) on {m['cpu']}, "
             f"{m['date']}, Blender {m['blender']}, tracer {m['tracer']}: each set-up built in Blender, exported by "
             f"the add-on and rendered by our path tracer, and rendered by Cycles (CPU, the same pixel filter and "
             f"Light Paths), {doc['width']}x{doc['height']}, {doc['spp']} spp each. Images: ours | Cycles | "
             "|difference| x 4. Ratios: our mean over Cycles' (the object, the whole image); at this sample count "
             "each carries a few tenths of a percent of noise, more for glass. tests/test_addon.py tests the same "
             "set-ups (the lights and cameras on their own scenes) with their tolerances.", "",
             "| set-up | object ours / Cycles | image ours / Cycles | warnings |", "|---|---:|---:|---|"]
    for r in doc["rows"]:
        warn = "; ".join(r["warnings"]) if r["warnings"] else ""
        lines.append(f"| {r['what']} | {r['object_ratio']:.3f} | {r['image_ratio']:.3f} | {warn} |")
    lines += [""]
    for r in doc["rows"]:
        lines += [f"**{r['name']}**: {r['what']}", "", f"![{r['name']}](images/addon/{r['name']}.png)", ""]
    lines += ["What the exporter converts and what it reports is listed in the README's Blender section (node graphs "
              "it cannot bake become node programs the C core runs per shading point: texture coordinates, Mapping, "
              "Math, Mix, ColorRamp, RGB Curves, Hue/Saturation, Fresnel, Layer Weight, Checker, Gradient, Noise, Voronoi, Wave, Magic, Brick and "
              "Image textures at any coordinates); what it does not convert yet (the Sky texture, fractal Voronoi, "
              "Light Path, sheen, subsurface, scattering volumes) is the Blender materials issue's."]
    if viewport is not None:
        from .bench_viewport import markdown as viewport_markdown
        page = viewport_markdown(viewport).split("\n")
        lines += ["", "## The viewport and F12 against Cycles", ""] + page[2:-1]    # its text under this heading
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation addon-gallery")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--only", default="", help="comma-separated set-up names")
    a = ap.parse_args(argv)
    import bpy
    import tracer
    from .timing import cpu_name
    names = [n for n in a.only.split(",") if n] or list(SETUPS)
    rows = []
    for name in names:
        row = render_setup(name, a.spp, a.out)
        rows.append(row)
        print(f"{name:16s} object {row['object_ratio']:.3f} image {row['image_ratio']:.3f}", flush=True)
    doc = {"width": W, "height": H, "spp": a.spp, "rows": rows,
           "machine": {"cpu": cpu_name(), "blender": bpy.app.version_string, "tracer": tracer.__version__,
                       "date": time.strftime("%Y-%m-%d")}}
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.join(a.out, "addon.json"), json.dumps(doc, indent=1))
    atomic_write_text(os.path.join(a.out, "addon.md"), markdown(doc))
    print("wrote", os.path.join(a.out, "addon.md"))
    return 0
