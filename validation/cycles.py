"""Build a tracer.Scene in Blender and render it with Cycles (CPU), for the benchmarks.

The reverse of the add-on's exporter, for the physically based subset the benchmarks use:
triangle meshes, spheres (as UV spheres of 128 x 64), SDFs and height fields (the Mitsuba
converter's tessellation); diffuse (Diffuse BSDF), conductor and rough conductor (Glossy BSDF,
GGX, roughness = sqrt(alpha); with a complex index the Metallic BSDF's physical-conductor
Fresnel), dielectric (Glass BSDF, roughness 0); area emitters (Emission shaders over the
material, made one-sided like ours by the Geometry node's Backfacing output), point lights
(power = 4 pi I), spot lights (spot size 2 x cutoff; Mitsuba's linear edge approximated by the
blend), sun lights (strength = irradiance); constant world colour or an image environment
(resampled into Blender's layout); perspective camera (sensor fit and focal length from fov).  Denoising and adaptive sampling are
off; the film is linear (Standard view transform) and read back as float32.
"""
from __future__ import annotations

import math
import os
import tempfile
import time

import numpy as np

from tracer.scene import types as T


def _empty_material(bpy, name):
    """A node material with nothing but its output node."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    return mat, nt, nt.nodes.new("ShaderNodeOutputMaterial")


def _material(bpy, m, name):
    mat, nt, out = _empty_material(bpy, name)
    if isinstance(m, T.DiffuseMaterial):
        b = nt.nodes.new("ShaderNodeBsdfDiffuse")
        b.inputs["Color"].default_value = (*m.reflectance, 1.0)
    elif isinstance(m, (T.ConductorMaterial, T.RoughConductorMaterial)) and any(e > 0 for e in m.eta):
        # a complex index: the Metallic BSDF's exact conductor Fresnel; its colour factor stands in
        # for specular_reflectance only when that is white (the benchmarks' materials)
        if tuple(m.specular_reflectance) != (1.0, 1.0, 1.0):
            raise ValueError("a conductor with both eta and a specular_reflectance has no Cycles equivalent here")
        b = nt.nodes.new("ShaderNodeBsdfMetallic")
        b.fresnel_type = "PHYSICAL_CONDUCTOR"
        b.distribution = "GGX"
        b.inputs["IOR"].default_value = tuple(m.eta)
        b.inputs["Extinction"].default_value = tuple(m.k)
        b.inputs["Roughness"].default_value = math.sqrt(getattr(m, "alpha", 0.0))
    elif isinstance(m, (T.ConductorMaterial, T.RoughConductorMaterial)):
        b = nt.nodes.new("ShaderNodeBsdfGlossy")
        b.distribution = "GGX"
        b.inputs["Color"].default_value = (*m.specular_reflectance, 1.0)
        b.inputs["Roughness"].default_value = math.sqrt(getattr(m, "alpha", 0.0))
    elif isinstance(m, T.DielectricMaterial):
        b = nt.nodes.new("ShaderNodeBsdfGlass")
        b.distribution = "GGX"               # Blender 5 has no "Sharp": roughness 0 is the smooth interface
        b.inputs["Roughness"].default_value = 0.0
        b.inputs["IOR"].default_value = m.int_ior / m.ext_ior
    else:
        raise ValueError(f"{type(m).__name__} has no Cycles equivalent here")
    nt.links.new(b.outputs[0], out.inputs["Surface"])
    return mat


def _emission(bpy, radiance, m, name):
    """Our one-sided area emitter over its material: Cycles' emission is two-sided, so its
    back is switched off by the Geometry node's Backfacing output (then only the material
    remains there); Cycles samples the light from both sides but finds nothing behind."""
    mat = _material(bpy, m, name)
    nt = mat.node_tree
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    bsdf = out.inputs["Surface"].links[0].from_socket
    e = nt.nodes.new("ShaderNodeEmission")
    s = max(radiance)
    e.inputs["Color"].default_value = (*(c / s for c in radiance), 1.0)
    e.inputs["Strength"].default_value = s   # Cycles' emission strength is radiance (W/m^2/sr)
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    mix = nt.nodes.new("ShaderNodeMixShader")
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(bsdf, add.inputs[0])
    nt.links.new(e.outputs[0], add.inputs[1])
    nt.links.new(geo.outputs["Backfacing"], mix.inputs["Fac"])
    nt.links.new(add.outputs[0], mix.inputs[1])      # front: material + emission
    nt.links.new(bsdf, mix.inputs[2])                # back: the material alone
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    return mat


CONFIG = "cpu2-nodenoise-noadaptive-noclamp-noblurglossy-box1"


def config_name(pixel_filter: tuple[str, float] = ("BOX", 1.0)) -> str:
    """The name of configure's set-up with that pixel filter, for the reference cache's keys."""
    return CONFIG if pixel_filter == ("BOX", 1.0) else CONFIG.replace("-box1", f"-{pixel_filter[0].lower()}{pixel_filter[1]:g}")


def configure(sc, width: int, height: int, max_depth: int, pixel_filter: tuple[str, float] = ("BOX", 1.0)) -> None:
    """Cycles set up as the comparisons need it: CPU, 2 threads, no denoising, no adaptive
    sampling, no clamping, no glossy filter, a one-pixel box filter (or pixel_filter: Cycles'
    type and width), Mitsuba's max_depth as bounces, 32-bit EXR (config_name names this set-up
    in the reference cache's key)."""
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.use_denoising = False
    sc.cycles.use_adaptive_sampling = False
    # Mitsuba's max_depth 2 is direct light only, Cycles' max_bounces 0
    sc.cycles.max_bounces = max(max_depth - 2, 0)
    sc.cycles.diffuse_bounces = sc.cycles.glossy_bounces = sc.cycles.transmission_bounces = sc.cycles.max_bounces
    sc.cycles.sample_clamp_direct = sc.cycles.sample_clamp_indirect = 0.0
    sc.cycles.blur_glossy = 0.0           # Filter Glossy (default 1): a biased firefly filter, off
    sc.cycles.pixel_filter_type, sc.cycles.filter_width = pixel_filter   # by default the one-pixel box, as Mitsuba's
    sc.render.threads_mode = "FIXED"
    sc.render.threads = 2
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = width, height, 100
    sc.view_settings.view_transform = "Standard"
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"


def blender_layout(bg: T.EnvmapBackground, scale: int = 4) -> np.ndarray:
    """The environment `bg` as an image in Blender's equirectangular layout with no rotation
    (background.c's "blender" layout): every texel's direction looked up in bg as the C core
    does (its layout, frame and rotation about +Z, bilinear)."""
    src = np.asarray(bg.pixels, np.float64)[..., :3]
    H, W = src.shape[:2]
    h, w = H * scale, W * scale
    u = (np.arange(w) + 0.5) / w
    t = (np.arange(h) + 0.5) / h                       # t = theta / pi from the zenith, top row first
    phi = 2 * np.pi * (0.5 - u)[None, :]
    theta = np.pi * t[:, None]
    d = np.stack(np.broadcast_arrays(np.cos(phi) * np.sin(theta), np.sin(phi) * np.sin(theta), np.cos(theta)), -1)
    a = math.radians(bg.rotation)
    rz = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    frame = np.asarray(bg.to_world, float).reshape(4, 4)[:3, :3] @ rz
    l = d @ frame                                      # frame^T d, row vectors
    if bg.layout == "mitsuba":
        us = np.mod(np.arctan2(l[..., 0], -l[..., 2]) / (2 * np.pi), 1.0)
        ts = np.arccos(np.clip(l[..., 1], -1, 1)) / np.pi
        x, y = us * W - 0.5, ts * (H - 1)              # texel centres along u, rows at v = j / (H - 1)
    else:
        us = np.mod(0.5 - np.arctan2(l[..., 1], l[..., 0]) / (2 * np.pi), 1.0)
        ts = 0.5 - np.arcsin(np.clip(l[..., 2], -1, 1)) / np.pi
        x, y = us * W - 0.5, ts * H - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    xa, xb = np.mod(x0, W), np.mod(x0 + 1, W)
    ya, yb = np.clip(y0, 0, H - 1), np.clip(y0 + 1, 0, H - 1)
    out = ((1 - fx) * (1 - fy) * src[ya, xa] + fx * (1 - fy) * src[ya, xb] + (1 - fx) * fy * src[yb, xa]
           + fx * fy * src[yb, xb])
    return out


def _aim(obj, d) -> None:
    """Turn a Blender light (it shines along its local -Z) to shine along d."""
    import mathutils
    obj.rotation_mode = "QUATERNION"
    obj.rotation_quaternion = mathutils.Vector((0, 0, -1)).rotation_difference(mathutils.Vector(tuple(d)))


def build(scene: T.Scene, width: int, height: int):
    import bpy
    import tracer
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    configure(sc, width, height, scene.render.max_depth)
    for i, o in enumerate(scene.objects):
        m = scene.materials[o.material] if isinstance(o.material, str) else o.material
        if isinstance(o.shape, T.Sphere):
            bpy.ops.mesh.primitive_uv_sphere_add(segments=128, ring_count=64, radius=o.shape.radius,
                                                 location=o.shape.center)
            bpy.ops.object.shade_smooth()
            obj = bpy.context.object
        elif isinstance(o.shape, (T.Mesh, T.Sdf, T.Heightfield)):
            if isinstance(o.shape, T.Mesh):
                d, smooth = o.shape.data, o.shape.smooth
            else:   # Cycles has neither: the Mitsuba converter's tessellation (smooth normals)
                from .mitsuba.tessellate import heightfield_mesh, sdf_mesh
                d = sdf_mesh(o.shape, 160)[0] if isinstance(o.shape, T.Sdf) else heightfield_mesh(o.shape, 320)[0]
                smooth = True
            me = bpy.data.meshes.new(f"m{i}")
            me.from_pydata(d.positions.astype(float).tolist(), [], d.faces.astype(int).tolist())
            obj = bpy.data.objects.new(f"o{i}", me)
            sc.collection.objects.link(obj)
            import mathutils
            obj.matrix_world = mathutils.Matrix(np.array(o.transform).reshape(4, 4).tolist())
            if smooth and d.normals is not None:
                for poly in me.polygons:
                    poly.use_smooth = True
        else:
            raise ValueError(f"objects[{i}]: {o.shape.type} is not built for Cycles")
        mat = _emission(bpy, o.emitter.radiance, m, f"e{i}") if o.emitter is not None else _material(bpy, m, f"mat{i}")
        obj.data.materials.append(mat)
    for i, l in enumerate(scene.lights):
        spot = isinstance(l, T.SpotLight) and l.falloff == "inverse_square" and l.texture is None
        if isinstance(l, T.PointLight) or spot:
            data = bpy.data.lights.new(f"l{i}", "SPOT" if spot else "POINT")
            data.energy = 4 * math.pi * l.intensity
            data.color = l.color
            data.shadow_soft_size = 0.0
            obj = bpy.data.objects.new(f"l{i}", data)
            obj.location = l.position
            if spot:
                # Blender's spot: the point light's power, spot_size the full cone, Spot Blend its
                # smoothstep edge; Mitsuba's linear edge from beam_width is approximated by the same
                # cone fraction (another function: benchmarked against Cycles' own reference)
                data.spot_size = math.radians(2 * l.cutoff_angle)
                beam = l.beam_width if l.beam_width is not None else 0.75 * l.cutoff_angle
                data.spot_blend = l.blend if l.edge == "cycles" else 1.0 - beam / l.cutoff_angle
                _aim(obj, np.asarray(l.look_at, float) - np.asarray(l.position, float))
        elif isinstance(l, T.DirectionalLight):
            data = bpy.data.lights.new(f"l{i}", "SUN")
            data.energy = l.irradiance
            data.color = l.color
            data.angle = 0.0
            obj = bpy.data.objects.new(f"l{i}", data)
            _aim(obj, np.asarray(l.direction, float))
        else:
            raise ValueError(f"lights[{i}]: {l.type} is not built for Cycles")
        sc.collection.objects.link(obj)
    world = bpy.data.worlds.new("w")
    world.use_nodes = True
    bg = scene.background
    node = world.node_tree.nodes["Background"]
    if isinstance(bg, T.EnvmapBackground):
        # Blender's Environment Texture is our "blender" layout with an identity frame: the map
        # resampled into it at 4x its resolution (bilinear, which the finer grid reproduces closely)
        tex = world.node_tree.nodes.new("ShaderNodeTexEnvironment")
        with tempfile.TemporaryDirectory(prefix="tracer-cycles-env-") as tmp:
            path = os.path.join(tmp, "env.exr")
            tracer.write_image(path, blender_layout(bg).astype(np.float32))
            tex.image = bpy.data.images.load(path)
            tex.image.pack()                   # into the .blend's memory: the file can go
        tex.image.colorspace_settings.name = "Linear Rec.709"
        tex.interpolation = "Linear"
        world.node_tree.links.new(tex.outputs["Color"], node.inputs["Color"])
        node.inputs["Strength"].default_value = bg.strength
    else:
        if not isinstance(bg, T.ConstantBackground):
            raise ValueError(f"background: {bg.type} is not built for Cycles")
        node.inputs["Color"].default_value = (*bg.color, 1)
        node.inputs["Strength"].default_value = 1.0
    sc.world = world
    cam = scene.camera
    if not isinstance(cam, T.PerspectiveCamera):
        raise ValueError(f"camera: a {cam.type} camera is not built for Cycles")
    cd = bpy.data.cameras.new("cam")
    cd.sensor_fit = {"x": "HORIZONTAL", "y": "VERTICAL", "larger": "AUTO"}.get(cam.fov_axis, "HORIZONTAL")
    cd.sensor_width = cd.sensor_height = 36.0
    cd.lens = 18.0 / math.tan(math.radians(cam.fov) / 2)
    cd.clip_start = 1e-3
    co = bpy.data.objects.new("cam", cd)
    sc.collection.objects.link(co)
    import mathutils
    u, v, w = T.camera_basis(cam.position, cam.look_at, cam.up)
    R = mathutils.Matrix([[u[0], v[0], -w[0], cam.position[0]], [u[1], v[1], -w[1], cam.position[1]],
                          [u[2], v[2], -w[2], cam.position[2]], [0, 0, 0, 1]])
    co.matrix_world = R
    sc.camera = co
    return sc


def render(sc, spp: int, seed: int = 0, warm: bool = False) -> tuple[np.ndarray, float]:
    """Render the configured scene: (image, seconds).  The seconds are the whole render call: Blender's
    scene sync, Cycles' render and the EXR written.  warm=True times what our and Mitsuba's render calls
    are timed for, a render of a scene already prepared: Blender's persistent data keeps the synced
    scene (BVH, kernels) from the previous warm call, and the image is saved after the clock stops."""
    import bpy
    import tracer
    sc.cycles.samples = spp
    sc.cycles.seed = seed
    sc.render.use_persistent_data = warm
    with tempfile.TemporaryDirectory(prefix="tracer-cycles-") as tmp:
        path = os.path.join(tmp, "r.exr")
        sc.render.filepath = path
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=not warm)
        seconds = time.perf_counter() - t0
        if warm:
            bpy.data.images["Render Result"].save_render(path)
        return tracer.read_image(path, "linear"), seconds


def open_blend(path: str, width: int, height: int, max_depth: int):
    """A committed .blend as it is (its own lights, camera and materials), set up like build()'s
    scenes: the benchmark's Cycles peer for a scene that was made in Blender."""
    import bpy
    bpy.ops.wm.open_mainfile(filepath=path)
    sc = bpy.context.scene
    configure(sc, width, height, max_depth)
    return sc


def reference(sc, key: str, spp: int, runs: int = 8) -> dict:
    """Cycles' own converged image of the configured scene `sc`: `runs` renders of `spp` samples
    (seeds 1000..), their mean and its variance, cached under `key` (the caller's description of
    the scene) in the validation's reference cache.  For scenes whose shading differs from
    Mitsuba's, Cycles' error is measured against this rather than against Mitsuba's image."""
    import hashlib
    import bpy
    from .compare import cached_runs, refs_dir
    tag = f"cycles-{bpy.app.version_string}-{CONFIG}-{key}-{spp}-{runs}"
    path = os.path.join(refs_dir(), hashlib.sha256(tag.encode()).hexdigest()[:16] + ".npz")
    return cached_runs(path, lambda k: render(sc, spp, 1000 + k), runs)
