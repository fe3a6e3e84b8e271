"""Convert a tracer.Scene into a Mitsuba 3 scene dictionary (mi.load_dict).

No hidden defaults: box pixel filter, float32 RGB film, independent sampler, the fov and
its axis explicit, twosided wrappers where our materials are two-sided, explicit IORs.
Supported: perspective and orthographic cameras; box and Gaussian pixel filters; spheres, disks,
cylinders, triangle meshes and, tessellated (validation/mitsuba/tessellate.py, the error reported),
SDFs and height fields (written as PLY with their uvs and mesh attributes, one file per shared mesh),
area emitters on them (constant or textured radiance); diffuse, plastic, roughplastic,
conductor, roughconductor (isotropic, anisotropic or textured roughness), dielectric,
roughdielectric (GGX or Beckmann), principled, principledthin, blendbsdf, mask, normalmap, bumpmap; image, checker and
mesh-attribute textures (the importer's uv conventions inverted); point, spot (textured),
directional and projector lights; constant environments and mitsuba-layout envmaps.  Anything
else raises NotConvertible naming the field, so a comparison never silently differs.
Our whitted integrator is compared against validation/mitsuba/whitted.py.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np

from tracer.scene import types as T
from tracer.scene.affine import placements
from tracer.scene.ply import write_ply


class NotConvertible(ValueError):
    pass


_VARIANT = None


def rfilter_dict(rs: T.RenderSettings) -> dict:
    """Our pixel filter as Mitsuba's <rfilter> (every one but Cycles' Blackman-Harris)."""
    from tracer.scene.mitsuba_xml import RFILTER_PARAMS
    if rs.pixel_filter not in RFILTER_PARAMS:
        raise NotConvertible(f"render.pixel_filter {rs.pixel_filter!r}: Mitsuba has no such filter")
    out = {"type": rs.pixel_filter}
    for k, (field_name, _) in RFILTER_PARAMS[rs.pixel_filter].items():
        out[k] = getattr(rs, field_name)
    return out


def variant() -> str:
    """llvm_ad_rgb when Mitsuba's LLVM backend loads (libLLVM >= 16), else scalar_rgb."""
    global _VARIANT
    if _VARIANT is None:
        import mitsuba as mi
        for v in ("llvm_ad_rgb", "scalar_rgb"):
            try:
                mi.set_variant(v)
                _VARIANT = v
                break
            except Exception:
                continue
        if _VARIANT is None:
            raise RuntimeError("no usable Mitsuba variant (llvm_ad_rgb or scalar_rgb)")
    else:
        import mitsuba as mi
        if mi.variant() != _VARIANT:      # someone (a test probing a BSDF) switched it
            mi.set_variant(_VARIANT)
    return _VARIANT


def rgb(c) -> dict:
    return {"type": "rgb", "value": [float(x) for x in c]}


def _to_uv(su: float, sv: float, tu: float, tv: float, b: float = 0.0, c: float = 0.0):
    """Mitsuba's to_uv for uv' = (s_u u + b v + t_u, c u + s_v v + t_v)."""
    import mitsuba as mi
    return mi.ScalarTransform4f([[su, b, 0, tu], [c, sv, 0, tv], [0, 0, 1, 0], [0, 0, 0, 1]])


def texture(t, path: str, *, scalar: bool = False, scale=None) -> dict:
    """One of our textures as Mitsuba's, inverting the importer's mapping (mitsuba_xml._texture):
    our shapes carry (u, 1 - v) of Mitsuba's uv, so an image texture of scale s and offset o is
    Mitsuba's to_uv (s_u, s_v, o_u, 1 - s_v - o_v), a checker of scale s and offset o is
    (s_u / 2, -s_v / 2, o_u / 2, o_v / 2 + s_v / 2).  scalar: the texture feeds a scalar
    (roughness, opacity, a weight), where Mitsuba's checkerboard has the opposite parity (the
    importer swapped its colours; they swap back).  scale: a colour to multiply the texture by
    (exact: the lookup is linear in the texels)."""
    import mitsuba as mi
    k = np.ones(3) if scale is None else np.asarray(scale, float)
    if isinstance(t, T.ImageTexture):
        if t.pixels is None:
            raise NotConvertible(f"{path}: the image texture's pixels are not loaded")
        px = np.ascontiguousarray(np.asarray(t.pixels, np.float32) * (k if t.pixels.shape[-1] == 3 else k[:1]),
                                  np.float32)
        # ours [[a, -b], [-c, d]] with offset (b + t_u, 1 - d - t_v), mitsuba_xml._texture's mapping inverted
        (a, mb), (mc, d) = T.uv_matrix(t)
        b, c = -mb, -mc
        ou, ov = (float(x) for x in t.offset)
        # the pixels are already decoded to linear values: raw, whatever the file's encoding
        return {"type": "bitmap", "bitmap": mi.Bitmap(px), "raw": True, "filter_type": t.filter,
                "wrap_mode": t.wrap, "to_uv": _to_uv(a, d, ou - b, 1.0 - d - ov, b, c)}
    if isinstance(t, T.CheckerTexture):
        c0, c1 = (np.asarray(c, float) * k for c in (t.color0, t.color1))
        if scalar:
            c0, c1 = c1, c0
        # ours 2 [[a, -b], [c, -d]] with offset 2 (b + t_u, d + t_v)
        (a2, mb2), (c2, md2) = T.uv_matrix(t)
        a, b, c, d = a2 / 2, -mb2 / 2, c2 / 2, -md2 / 2
        ou, ov = (float(x) for x in t.offset)
        to_uv = _to_uv(a, d, ou / 2 - b, ov / 2 - d, b, c)
        if scalar and np.ptp(c0) == 0 and np.ptp(c1) == 0:
            # a grey scalar checkerboard as Mitsuba's float one (its rgb colours must be <= 1)
            return {"type": "checkerboard", "color0": float(c0[0]), "color1": float(c1[0]), "to_uv": to_uv}
        return {"type": "checkerboard", "color0": rgb(c0), "color1": rgb(c1), "to_uv": to_uv}
    if isinstance(t, T.AttributeTexture):
        if scale is not None and not np.allclose(k, 1.0):
            raise NotConvertible(f"{path}: a scaled mesh attribute is not converted")
        return {"type": "mesh_attribute", "name": t.name}
    raise NotConvertible(f"{path}: {getattr(t, 'type', type(t).__name__)} textures are not converted")


def _color(v, path: str, scale=None):
    """An RGB value or a texture."""
    if isinstance(v, tuple):
        return rgb(np.asarray(v, float) * (1.0 if scale is None else np.asarray(scale, float)))
    return texture(v, path, scale=scale)


def _scalar(v, path: str):
    return float(v) if isinstance(v, (int, float)) else texture(v, path, scalar=True)


def _two(b: dict, two_sided: bool) -> dict:
    return {"type": "twosided", "bsdf": b} if two_sided else b


def _roughness(m, path: str) -> dict:
    """alpha (or alpha_u / alpha_v, constants or textures) of a rough material."""
    au = texture(m.alpha_texture, path + ".alpha_texture", scalar=True) if getattr(m, "alpha_texture", None) else float(m.alpha)
    av = (texture(m.alpha_v_texture, path + ".alpha_v_texture", scalar=True) if getattr(m, "alpha_v_texture", None)
          else None if getattr(m, "alpha_v", None) is None else float(m.alpha_v))
    if av is None:
        return {"distribution": m.distribution, "alpha": au}
    return {"distribution": m.distribution, "alpha_u": au, "alpha_v": av}


def _hide_emitters(scene: T.Scene) -> bool:
    """Mitsuba hides emitters from the camera all together (the path integrator's
    hide_emitters), not object by object: convertible when the objects hidden from the camera
    are exactly the area emitters (as a Blender scene's lights are), or none."""
    hidden = [i for i, o in enumerate(scene.objects) if not o.camera_visible]
    emitters = [i for i, o in enumerate(scene.objects) if o.emitter is not None]
    if scene.render.hide_emitters:
        if hidden:
            raise NotConvertible(f"objects{hidden}.camera_visible: with render.hide_emitters Mitsuba has no "
                                 "objects hidden from the camera")
        return True
    if not hidden:
        return False
    if hidden == emitters:
        return True
    raise NotConvertible(f"objects{hidden}.camera_visible: Mitsuba can hide all area emitters from the camera "
                         "(hide_emitters), not a chosen set of objects")


def _has_normal_map(m) -> bool:
    if isinstance(m, T.NormalMapMaterial):
        return True
    return any(_has_normal_map(getattr(m, k)) for k in ("a", "b", "material") if getattr(m, k, None) is not None)


def _bsdf(m, path: str) -> dict:
    """A two-sided material gets Mitsuba's twosided around itself, inside any mask, normal or
    bump map around it (where the importer's twosided flag lands too; Mitsuba refuses a
    twosided around a mask, whose null lobe transmits)."""
    if isinstance(m, (T.NormalMapMaterial, T.BumpMapMaterial, T.MaskMaterial)):
        inner = _bsdf(m.material, path + ".material")
        if isinstance(m, T.NormalMapMaterial):
            return {"type": "normalmap", "normalmap": texture(m.normal_map, path + ".normal_map"), "bsdf": inner}
        if isinstance(m, T.BumpMapMaterial):
            return {"type": "bumpmap", "height": texture(m.height, path + ".height"), "scale": float(m.scale),
                    "bsdf": inner}
        return {"type": "mask", "opacity": _scalar(m.opacity, path + ".opacity"), "bsdf": inner}
    two = bool(getattr(m, "two_sided", False))
    if isinstance(m, T.DiffuseMaterial):
        return _two({"type": "diffuse", "reflectance": _color(m.reflectance, path + ".reflectance")}, two)
    if isinstance(m, T.ConductorMaterial):
        b = {"type": "conductor", "eta": rgb(m.eta), "k": rgb(m.k), "specular_reflectance": rgb(m.specular_reflectance)}
        return _two(b, two)
    if isinstance(m, T.RoughConductorMaterial):
        b = {"type": "roughconductor", **_roughness(m, path), "eta": rgb(m.eta), "k": rgb(m.k),
             "specular_reflectance": rgb(m.specular_reflectance)}
        return _two(b, two)
    if isinstance(m, T.RoughDielectricMaterial):
        return {"type": "roughdielectric", **_roughness(m, path),
                "int_ior": float(m.int_ior), "ext_ior": float(m.ext_ior),
                "specular_reflectance": rgb(m.specular_reflectance),
                "specular_transmittance": rgb(m.specular_transmittance)}
    if isinstance(m, (T.PlasticMaterial, T.RoughPlasticMaterial)):
        b = {"type": m.type, "diffuse_reflectance": _color(m.diffuse_reflectance, path + ".diffuse_reflectance"),
             "specular_reflectance": rgb(m.specular_reflectance), "int_ior": float(m.int_ior),
             "ext_ior": float(m.ext_ior), "nonlinear": bool(m.nonlinear)}
        if isinstance(m, T.RoughPlasticMaterial):
            b.update(distribution=m.distribution, alpha=float(m.alpha))
        return _two(b, two)
    if isinstance(m, (T.DielectricMaterial, T.ThinDielectricMaterial)):
        return {"type": m.type, "int_ior": float(m.int_ior), "ext_ior": float(m.ext_ior),
                "specular_reflectance": rgb(m.specular_reflectance),
                "specular_transmittance": rgb(m.specular_transmittance)}
    if isinstance(m, (T.PrincipledMaterial, T.PrincipledThinMaterial)):
        from tracer.scene.mitsuba_xml import PRINCIPLED_WEIGHTS
        b = {"type": m.type, "base_color": _color(m.base_color, path + ".base_color")}
        b.update({k: _scalar(getattr(m, k), f"{path}.{k}") for k in PRINCIPLED_WEIGHTS[m.type]})
        if isinstance(m, T.PrincipledThinMaterial):
            return b
        if m.eta is not None:
            b["eta"] = float(m.eta)
        else:
            b["specular"] = float(m.specular)
        return b
    if isinstance(m, T.BlendMaterial):
        return {"type": "blendbsdf", "weight": _scalar(m.weight, path + ".weight"),
                "a": _bsdf(m.a, path + ".a"), "b": _bsdf(m.b, path + ".b")}
    if isinstance(m, T.BlenderPrincipledMaterial):
        raise NotConvertible(f"{path}: Blender's Principled BSDF (blender_principled) has no Mitsuba equivalent "
                             "(Mitsuba's principled is another model: Disney's); compare it with Cycles instead")
    raise NotConvertible(f"{path}: {m.type} materials have no Mitsuba equivalent (physically based ones do)")


def _look_at(position, target, up) -> "object":
    """Mitsuba's look_at, with the up hint replaced by a perpendicular axis if it is parallel
    to the view direction."""
    import mitsuba as mi
    o, t, u = (np.asarray(v, float) for v in (position, target, up))
    dvec = t - o
    if np.linalg.norm(np.cross(dvec, u)) < 1e-6 * np.linalg.norm(dvec) * max(np.linalg.norm(u), 1e-300):
        u = np.array([0.0, 1.0, 0.0]) if abs(dvec[2]) >= 0.99 * np.linalg.norm(dvec) else np.array([0.0, 0.0, 1.0])
    return mi.ScalarTransform4f().look_at(origin=o.tolist(), target=t.tolist(), up=u.tolist())


def to_mitsuba(scene: T.Scene, *, spp: int, width: int | None = None, height: int | None = None,
               max_depth: int | None = None, rr_depth: int | None = None, workdir: str | None = None,
               moment: bool = False, integrator: str = "path", tessellation: int = 160,
               report: dict | None = None, sampler: str = "independent") -> dict:
    """sampler: Mitsuba's sampler plugin (independent for the validation's statistics; the
    benchmarks also time multijitter).  integrator: "path" (Mitsuba's path, for our path tracer) or "whitted" (the reference
    integrator of validation/mitsuba/whitted.py, for our whitted).  SDFs and height fields
    become meshes (validation/mitsuba/tessellate.py: an SDF's grid has `tessellation` cells
    along its longest side, a height field twice that); report, when given, receives
    report["tessellation"] = [{object, shape, triangles, error}] with the error in scene units."""
    import mitsuba as mi
    variant()
    rs = scene.render
    w, h = width or rs.width, height or rs.height
    workdir = workdir or tempfile.mkdtemp(prefix="tracer-mi-")
    cam = scene.camera
    if isinstance(cam, T.PanoramicCamera):
        raise NotConvertible(f"camera: a panoramic camera ({cam.projection}) has no Mitsuba 3 sensor")
    from tracer.scene.pack import pack_camera
    from tracer.scene.records import CAMERA as C
    row = pack_camera(cam, w, h)
    shift_u, shift_v = row[C.shift_x], row[C.shift_y]     # the lens shift on the image plane (our pack_camera's)
    off = np.zeros(3)
    if isinstance(cam, T.OrthographicCamera):
        # an orthographic shift is a translation of the view in its plane
        u, v, _ = T.camera_basis(cam.position, cam.look_at, cam.up)
        off = np.asarray(u) * shift_u + np.asarray(v) * shift_v
    to_world = mi.ScalarTransform4f().look_at(origin=list(map(float, np.add(cam.position, off))),
                                             target=list(map(float, np.add(cam.look_at, off))),
                                             up=list(map(float, cam.up)))
    rfilter = rfilter_dict(rs)
    film = {"type": "hdrfilm", "width": int(w), "height": int(h), "rfilter": rfilter,
            "pixel_format": "rgb", "component_format": "float32"}
    if rs.region is not None:
        from tracer.render import scaled_region
        x0, y0, x1, y1 = scaled_region(rs.region, rs.width, rs.height, w, h)
        film.update(crop_offset_x=x0, crop_offset_y=y0, crop_width=x1 - x0, crop_height=y1 - y0)
    sampler = {"type": sampler, "sample_count": int(spp)}
    clips = {"near_clip": max(float(cam.near_clip), 1e-4)}
    if cam.far_clip > 0:
        clips["far_clip"] = float(cam.far_clip)
    if isinstance(cam, T.PerspectiveCamera):
        if cam.aperture_radius > 0 and cam.aperture_shape != "disk":
            raise NotConvertible("camera.aperture_shape: Mitsuba's thinlens has a disk aperture")
        sensor = {"type": "perspective", "fov": float(cam.fov), "fov_axis": cam.fov_axis, **clips,
                  "to_world": to_world, "film": film, "sampler": sampler}
        if cam.aperture_radius > 0:
            sensor.update(type="thinlens", aperture_radius=float(cam.aperture_radius),
                          focus_distance=float(cam.focus_distance))
        if shift_u or shift_v:
            # Mitsuba's principal point offset is a fraction of the film, its y running down
            sensor["principal_point_offset_x"] = float(shift_u / (2.0 * row[C.half_w]))
            sensor["principal_point_offset_y"] = float(-shift_v / (2.0 * row[C.half_h]))
    else:
        hx, hy = T.half_extents(cam.fov_axis, w, h, cam.size)
        sensor = {"type": "orthographic", "to_world": to_world @ mi.ScalarTransform4f().scale([hx, hx, 1.0]),
                  **clips, "film": film, "sampler": sampler}
    if integrator == "whitted":
        if any(not o.camera_visible for o in scene.objects):
            raise NotConvertible("camera_visible: the Whitted reference integrator does not hide objects from the camera")
        from .whitted import register
        register()
        integ = {"type": "tracer_whitted", "max_depth": int(rs.max_depth if max_depth is None else max_depth)}
    elif integrator == "path":
        integ = {"type": "path", "max_depth": int(rs.max_depth if max_depth is None else max_depth),
                 "rr_depth": int(rs.rr_depth if rr_depth is None else rr_depth),
                 "hide_emitters": _hide_emitters(scene)}
    else:
        raise NotConvertible(f"integrator {integrator!r}: no Mitsuba reference (path and whitted have one)")
    d: dict = {"type": "scene", "integrator": {"type": "moment", "nested": integ} if moment else integ,
               "sensor": sensor}
    bg = scene.background
    if isinstance(bg, T.ConstantBackground):
        if any(bg.color):
            d["environment"] = {"type": "constant", "radiance": rgb(bg.color)}
    elif isinstance(bg, T.EnvmapBackground) and bg.layout == "mitsuba":
        a = np.radians(bg.rotation)
        rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
        F = np.eye(4)
        F[:3, :3] = np.asarray(bg.to_world, float).reshape(4, 4)[:3, :3] @ rz
        d["environment"] = {"type": "envmap", "bitmap": mi.Bitmap(np.ascontiguousarray(bg.pixels, np.float32)),
                            "scale": float(bg.strength), "to_world": mi.ScalarTransform4f(F.tolist())}
    elif isinstance(bg, T.EnvmapBackground):
        raise NotConvertible("background: a blender-layout envmap interpolates its rows at texel centres, Mitsuba's "
                             "envmap at v = j/(H-1); use layout \"mitsuba\" for a scene to compare")
    else:
        raise NotConvertible(f"background: {bg.type} backgrounds are not converted (constant and envmap ones are)")
    for i, l in enumerate(scene.lights):
        p = f"lights[{i}]"
        if isinstance(l, T.PointLight) and l.falloff == "inverse_square":
            d[f"light{i}"] = {"type": "point", "position": list(map(float, l.position)),
                              "intensity": rgb(np.asarray(l.color) * l.intensity)}
        elif isinstance(l, T.SpotLight) and l.falloff == "inverse_square":
            if l.edge != "mitsuba":
                raise NotConvertible(f"{p}.edge: Mitsuba's spot has its own (linear) edge, not Cycles' smoothstep")
            s = {"type": "spot", "intensity": rgb(np.asarray(l.color) * l.intensity),
                 "cutoff_angle": float(l.cutoff_angle),
                 "beam_width": float(l.beam_width if l.beam_width is not None else 0.75 * l.cutoff_angle),
                 "to_world": _look_at(l.position, l.look_at, l.up)}
            if l.texture is not None:
                s["texture"] = texture(l.texture, p + ".texture")
            d[f"light{i}"] = s
        elif isinstance(l, T.ProjectorLight) and l.falloff == "inverse_square":
            if isinstance(l.irradiance, tuple):
                if abs(l.aspect - 1.0) > 1e-9:
                    raise NotConvertible(f"{p}.aspect: Mitsuba's projector takes its aspect from its image; "
                                         "a constant irradiance projects a square")
                irr = rgb(np.asarray(l.irradiance, float) * np.asarray(l.color, float))
            else:
                irr = texture(l.irradiance, p + ".irradiance", scale=l.color)
                px = getattr(l.irradiance, "pixels", None)
                if px is not None and abs(px.shape[1] / px.shape[0] - l.aspect) > 1e-6 * l.aspect:
                    raise NotConvertible(f"{p}.aspect: {l.aspect} differs from the image's {px.shape[1]}/{px.shape[0]}, "
                                         "which Mitsuba's projector uses")
            d[f"light{i}"] = {"type": "projector", "irradiance": irr, "scale": float(l.intensity), "fov": float(l.fov),
                              "to_world": _look_at(l.position, l.look_at, l.up)}
        elif isinstance(l, T.DirectionalLight):
            if l.angle > 0:
                raise NotConvertible(f"{p}.angle: Mitsuba's directional light is a delta light (no disk)")
            d[f"light{i}"] = {"type": "directional", "direction": list(map(float, l.direction)),
                              "irradiance": rgb(np.asarray(l.color) * l.irradiance)}
        else:
            raise NotConvertible(f"{p}: {l.type} lights (falloff {getattr(l, 'falloff', '-')}) have no Mitsuba equivalent")
    plys: dict = {}
    for i, o in enumerate(scene.objects):
        p = f"objects[{i}]"
        if o.emitter is not None and o.emitter.transparent:
            raise NotConvertible(f"{p}.emitter.transparent: Mitsuba's area emitters are surfaces (they block light)")
        if o.emitter is not None and o.emitter.spot is not None:
            raise NotConvertible(f"{p}.emitter.spot: Mitsuba's area emitters have no spot cone")
        if o.interior is not None and any(o.interior.sigma_a):
            raise NotConvertible(f"{p}.interior: an absorbing interior needs Mitsuba's volpath integrator (the "
                                 "converter writes path)")
        m = scene.materials[o.material] if isinstance(o.material, str) else o.material
        bsdf = _bsdf(m, p + ".material")
        Ws = placements(o.transform, o.instances)
        for k, M in enumerate(Ws):          # an object with instances: a shape a placement
            sh = _shape(o, M, bsdf, p, i, workdir, tessellation, report, plys, m)
            d[f"shape{i}" if len(Ws) == 1 else f"shape{i}_{k}"] = sh
    return d


def _shape(o, M, bsdf, p, i, workdir, tessellation, report, plys, m) -> dict:
    """Object o placed by M as a Mitsuba shape (plys: the mesh files written so far, by mesh;
    tessellated SDFs and height fields are among them, so the placements share one)."""
    import mitsuba as mi
    if isinstance(o.shape, T.Sphere):
        c = (M @ np.array([*o.shape.center, 1.0]))[:3]
        r = o.shape.radius * float(np.cbrt(abs(np.linalg.det(M[:3, :3]))))
        sh = {"type": "sphere", "center": list(map(float, c)), "radius": float(r), "bsdf": bsdf}
    elif isinstance(o.shape, (T.Sdf, T.Heightfield)):
        # Mitsuba has neither: a mesh fine enough to compare, its error reported
        from .tessellate import heightfield_mesh, sdf_mesh
        path = plys.get(("tessellated", i))
        if path is None:
            try:
                mesh, err = (sdf_mesh(o.shape, tessellation) if isinstance(o.shape, T.Sdf)
                             else heightfield_mesh(o.shape, 2 * tessellation))
            except ValueError as e:
                raise NotConvertible(f"{p}.shape: {e}") from None
            path = plys[("tessellated", i)] = os.path.join(workdir, f"tessellated{i}.ply")
            write_ply(path, mesh)
            if report is not None:
                report.setdefault("tessellation", []).append(
                    {"object": i, "shape": o.shape.type, "triangles": int(len(mesh.faces)), "error": err})
        sh = {"type": "ply", "filename": path, "face_normals": False,
              "to_world": mi.ScalarTransform4f(M.tolist()), "bsdf": bsdf}
    elif isinstance(o.shape, (T.Disk, T.Cylinder)):
        h = o.shape.height if isinstance(o.shape, T.Cylinder) else 1.0
        W = M @ np.diag([o.shape.radius, o.shape.radius, h, 1.0])
        sh = {"type": o.shape.type, "to_world": mi.ScalarTransform4f(W.tolist()), "bsdf": bsdf}
    elif isinstance(o.shape, T.Mesh):
        data = o.shape.data
        if "vertex_tangent" in data.attributes and _has_normal_map(m):
            raise NotConvertible(f"{p}.shape: the mesh's vertex tangents (Blender's MikkTSpace frame) frame its "
                                 "normal map; Mitsuba's normalmap frames it by dp/du")
        key = (id(data), bool(o.shape.smooth))
        if key not in plys:         # instances share one file, as they share one mesh
            plys[key] = os.path.join(workdir, f"mesh{len(plys)}.ply")
            # Mitsuba's PLY uv is (u, v) where ours is (u, 1 - v)
            uvs = None if data.uvs is None else np.stack([data.uvs[:, 0], 1.0 - data.uvs[:, 1]], 1).astype(np.float32)
            write_ply(plys[key], T.TriangleMesh(positions=data.positions, faces=data.faces,
                                                normals=data.normals if o.shape.smooth else None, uvs=uvs,
                                                attributes=data.attributes))
        sh = {"type": "ply", "filename": plys[key],
              "face_normals": not (o.shape.smooth and data.normals is not None),
              "to_world": mi.ScalarTransform4f(M.tolist()), "bsdf": bsdf}
    else:
        raise NotConvertible(f"{p}.shape: {o.shape.type} shapes are not converted (spheres, disks, cylinders, "
                             "meshes, SDFs and height fields are)")
    if o.emitter is not None:
        e = o.emitter
        sh["emitter"] = {"type": "area", "radiance": rgb(e.radiance) if e.texture is None
                         else texture(e.texture, p + ".emitter.texture", scale=e.radiance)}
    return sh
