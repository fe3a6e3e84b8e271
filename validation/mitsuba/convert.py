"""Convert a tracer.Scene into a Mitsuba 3 scene dictionary (mi.load_dict).

No hidden defaults: box pixel filter, float32 RGB film, independent sampler, the fov and
its axis explicit, twosided wrappers where our materials are two-sided, explicit IORs.
Supported: perspective and orthographic cameras; spheres and triangle meshes (written as
PLY), area emitters on them; diffuse, plastic and roughplastic (constant reflectance),
conductor, roughconductor, dielectric, roughdielectric (GGX or Beckmann); point, spot and
directional lights; constant environments and mitsuba-layout envmaps.  Anything else raises
NotConvertible naming the field, so a comparison never silently differs.
Our whitted integrator is compared against validation/mitsuba/whitted.py.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np

from tracer.scene import types as T
from tracer.scene.ply import write_ply


class NotConvertible(ValueError):
    pass


_VARIANT = None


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
    return _VARIANT


def rgb(c) -> dict:
    return {"type": "rgb", "value": [float(x) for x in c]}


def _bsdf(m, path: str) -> dict:
    if isinstance(m, T.DiffuseMaterial):
        if not isinstance(m.reflectance, tuple):
            raise NotConvertible(f"{path}.reflectance: textures are not converted (use an RGB value)")
        b = {"type": "diffuse", "reflectance": rgb(m.reflectance)}
        return {"type": "twosided", "bsdf": b} if m.two_sided else b
    if isinstance(m, T.ConductorMaterial):
        b = {"type": "conductor", "eta": rgb(m.eta), "k": rgb(m.k), "specular_reflectance": rgb(m.specular_reflectance)}
        return {"type": "twosided", "bsdf": b} if m.two_sided else b
    if isinstance(m, T.RoughConductorMaterial):
        b = {"type": "roughconductor", "distribution": m.distribution, "alpha": float(m.alpha), "eta": rgb(m.eta),
             "k": rgb(m.k), "specular_reflectance": rgb(m.specular_reflectance)}
        return {"type": "twosided", "bsdf": b} if m.two_sided else b
    if isinstance(m, T.RoughDielectricMaterial):
        return {"type": "roughdielectric", "distribution": m.distribution, "alpha": float(m.alpha),
                "int_ior": float(m.int_ior), "ext_ior": float(m.ext_ior),
                "specular_reflectance": rgb(m.specular_reflectance),
                "specular_transmittance": rgb(m.specular_transmittance)}
    if isinstance(m, (T.PlasticMaterial, T.RoughPlasticMaterial)):
        if not isinstance(m.diffuse_reflectance, tuple):
            raise NotConvertible(f"{path}.diffuse_reflectance: textures are not converted (use an RGB value)")
        b = {"type": m.type, "diffuse_reflectance": rgb(m.diffuse_reflectance),
             "specular_reflectance": rgb(m.specular_reflectance), "int_ior": float(m.int_ior),
             "ext_ior": float(m.ext_ior), "nonlinear": bool(m.nonlinear)}
        if isinstance(m, T.RoughPlasticMaterial):
            b.update(distribution=m.distribution, alpha=float(m.alpha))
        return {"type": "twosided", "bsdf": b} if m.two_sided else b
    if isinstance(m, T.DielectricMaterial):
        return {"type": "dielectric", "int_ior": float(m.int_ior), "ext_ior": float(m.ext_ior),
                "specular_reflectance": rgb(m.specular_reflectance),
                "specular_transmittance": rgb(m.specular_transmittance)}
    if isinstance(m, T.BlendMaterial):
        if not isinstance(m.weight, (int, float)):
            raise NotConvertible(f"{path}.weight: textures are not converted (use a value)")
        return {"type": "blendbsdf", "weight": float(m.weight), "a": _bsdf(m.a, path + ".a"), "b": _bsdf(m.b, path + ".b")}
    raise NotConvertible(f"{path}: {m.type} materials have no Mitsuba equivalent (physically based ones do)")


def to_mitsuba(scene: T.Scene, *, spp: int, width: int | None = None, height: int | None = None,
               max_depth: int | None = None, rr_depth: int | None = None, workdir: str | None = None,
               moment: bool = False, integrator: str = "path") -> dict:
    """integrator: "path" (Mitsuba's path, for our path tracer) or "whitted" (the reference
    integrator of validation/mitsuba/whitted.py, for our whitted)."""
    import mitsuba as mi
    variant()
    rs = scene.render
    w, h = width or rs.width, height or rs.height
    workdir = workdir or tempfile.mkdtemp(prefix="tracer-mi-")
    cam = scene.camera
    to_world = mi.ScalarTransform4f().look_at(origin=list(map(float, cam.position)),
                                             target=list(map(float, cam.look_at)), up=list(map(float, cam.up)))
    film = {"type": "hdrfilm", "width": int(w), "height": int(h), "rfilter": {"type": "box"},
            "pixel_format": "rgb", "component_format": "float32"}
    sampler = {"type": "independent", "sample_count": int(spp)}
    if isinstance(cam, T.PerspectiveCamera):
        if cam.aperture_radius > 0:
            raise NotConvertible("camera.aperture_radius: thin-lens cameras are not converted")
        sensor = {"type": "perspective", "fov": float(cam.fov), "fov_axis": cam.fov_axis,
                  "near_clip": max(float(cam.near_clip), 1e-4), "to_world": to_world, "film": film, "sampler": sampler}
    else:
        hx, hy = T.half_extents(cam.fov_axis, w, h, cam.size)
        sensor = {"type": "orthographic", "to_world": to_world @ mi.ScalarTransform4f().scale([hx, hx, 1.0]),
                  "film": film, "sampler": sampler}
    if integrator == "whitted":
        from .whitted import register
        register()
        integ = {"type": "tracer_whitted", "max_depth": int(rs.max_depth if max_depth is None else max_depth)}
    elif integrator == "path":
        integ = {"type": "path", "max_depth": int(rs.max_depth if max_depth is None else max_depth),
                 "rr_depth": int(rs.rr_depth if rr_depth is None else rr_depth), "hide_emitters": False}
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
            d[f"light{i}"] = {"type": "spot", "intensity": rgb(np.asarray(l.color) * l.intensity),
                              "cutoff_angle": float(l.cutoff_angle),
                              "beam_width": float(l.beam_width if l.beam_width is not None else 0.75 * l.cutoff_angle),
                              "to_world": mi.ScalarTransform4f().look_at(origin=list(map(float, l.position)),
                                                                        target=list(map(float, l.look_at)),
                                                                        up=[0.0, 0.0, 1.0] if abs(np.subtract(l.look_at, l.position)[2]) < 0.99 * np.linalg.norm(np.subtract(l.look_at, l.position)) else [0.0, 1.0, 0.0])}
        elif isinstance(l, T.DirectionalLight):
            d[f"light{i}"] = {"type": "directional", "direction": list(map(float, l.direction)),
                              "irradiance": rgb(np.asarray(l.color) * l.irradiance)}
        else:
            raise NotConvertible(f"{p}: {l.type} lights (falloff {getattr(l, 'falloff', '-')}) have no Mitsuba equivalent")
    for i, o in enumerate(scene.objects):
        p = f"objects[{i}]"
        m = scene.materials[o.material] if isinstance(o.material, str) else o.material
        bsdf = _bsdf(m, p + ".material")
        M = np.asarray(o.transform, float).reshape(4, 4)
        if isinstance(o.shape, T.Sphere):
            c = (M @ np.array([*o.shape.center, 1.0]))[:3]
            r = o.shape.radius * float(np.cbrt(abs(np.linalg.det(M[:3, :3]))))
            sh = {"type": "sphere", "center": list(map(float, c)), "radius": float(r), "bsdf": bsdf}
        elif isinstance(o.shape, T.Mesh):
            data = o.shape.data
            path = os.path.join(workdir, f"mesh{i}.ply")
            write_ply(path, T.TriangleMesh(positions=data.positions, faces=data.faces,
                                           normals=data.normals if o.shape.smooth else None))
            sh = {"type": "ply", "filename": path, "face_normals": not (o.shape.smooth and data.normals is not None),
                  "to_world": mi.ScalarTransform4f(M.tolist()), "bsdf": bsdf}
        else:
            raise NotConvertible(f"{p}.shape: {o.shape.type} shapes are not converted (spheres and meshes are)")
        if o.emitter is not None:
            sh["emitter"] = {"type": "area", "radiance": rgb(o.emitter.radiance)}
        d[f"shape{i}"] = sh
    return d
