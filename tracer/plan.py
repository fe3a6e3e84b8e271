"""The render plan: which parts of the method a compiled scene uses and which it skips.

`tracer info SCENE` prints it.  Every skip listed here is one the C core makes (the data it
is given at commit decides, there are no per-scene compiled kernels): a scene without lights
or emitters casts no shadow rays, one without transmissive materials no refraction rays, one
without implicit shapes never marches, a scene of a few bounded objects walks no top-level
tree, whitted recursion ends at the first surface that neither reflects nor transmits, a sphere
whose material reads no texture coordinates or tangents skips computing them, the path tracer
forms no stratified number that a bounce's light or material does not read (which light when
there is one, where on a point or spot light, which lobe of a Lambertian), and a height
field's march skips the stretches of a ray its min-max pyramid proves clear.
`python -m validation bench skips` measures the acceleration skips on against off.
"""
from __future__ import annotations

from typing import NamedTuple

from .scene import types as T


class Step(NamedTuple):
    name: str
    used: bool
    why: str


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def plan(compiled) -> list[Step]:
    """The steps of a render of `compiled` (a tracer.CompiledScene) with its own settings."""
    sc, f, st = compiled.scene, compiled.features, compiled.stats()
    rs = sc.render
    path = rs.integrator == "path"
    recursive = rs.integrator in ("path", "whitted")
    shapes = f["shapes"]
    lit = bool(sc.lights) or f["area_emitters"] > 0 or (path and f["background"] == "envmap")
    steps = []
    n_lights = len(sc.lights) + f["area_emitters"]
    if rs.integrator == "raycast":
        steps.append(Step("shadow rays", False, "raycast shades with the normal only"))
    else:
        steps.append(Step("shadow rays", lit, _count(n_lights, "light or emitter", "lights and emitters") if n_lights
                          else ("the environment" if lit else "no lights or emitters")))
    if path:
        steps.append(Step("BSDF sampling", rs.max_depth < 0 or rs.max_depth > 1,
                          f"bounces up to max depth {rs.max_depth}" if rs.max_depth != 1 else "max depth 1: emitters only"))
        rr = rs.max_depth < 0 or rs.rr_depth < rs.max_depth
        steps.append(Step("Russian roulette", rr, f"from depth {rs.rr_depth}" if rr
                          else f"rr_depth {rs.rr_depth} >= max depth"))
    if recursive and not path:
        refl = f["reflection"] or f["refraction"]
        steps.append(Step("reflection rays", refl, "reflective materials" if f["reflection"] else
                          ("Fresnel reflection off transmissive materials" if refl else
                           "no reflective material: no recursion")))
    if recursive:
        steps.append(Step("refraction rays", f["refraction"], "transmissive materials" if f["refraction"]
                          else "no transmissive material"))
    marched = sorted(k for k in shapes if k in ("sdf", "heightfield"))
    steps.append(Step("ray marching", bool(marched), ", ".join(f"{shapes[k]} {k}" for k in marched) if marched
                      else "no implicit shapes or height fields"))
    fields = [o.shape for o in sc.objects if isinstance(o.shape, T.Heightfield)]
    if fields:
        n_skip = sum(1 for h in fields if h.skip_empty)
        steps.append(Step("empty-space skipping", n_skip > 0,
                          f"a min-max pyramid for {n_skip} of {_count(len(fields), 'height field', 'height fields')}"
                          if n_skip else "skip_empty is off"))
    nb = st["bounded_objects"]
    steps.append(Step("top-level BVH", bool(st["top_level_bvh"]),
                      _count(nb, "bounded object", "bounded objects") + ("" if st["top_level_bvh"] else
                      (" tested one by one" if nb else " besides the world mesh"))))
    meshes = shapes.get("mesh", 0)
    steps.append(Step("world-space mesh BVH", st["world_objects"] > 0,
                      f"{st['world_objects']} mesh objects flattened" if st["world_objects"] else
                      ("no meshes" if not meshes else "none qualifies: meshes used more than once, or a lone mesh "
                       "of more than 65536 triangles")))
    if st["meshes"]:
        steps.append(Step("per-mesh BVHs", st["mesh_bvhs"] > 0,
                          f"{st['mesh_bvhs']} of {_count(st['meshes'], 'mesh', 'meshes')}, the ones walked on their "
                          "own" if st["mesh_bvhs"] else "every mesh is only in the world mesh"))
    steps.append(Step("textures", bool(f["textures"]), ", ".join(f["textures"]) or "constant materials"))
    spheres, no_uv = shapes.get("sphere", 0), st["uv_skipped"]
    if spheres:
        steps.append(Step("sphere uv and tangents", no_uv < spheres,
                          "no sphere's material reads them" if no_uv == spheres else
                          f"{_count(spheres - no_uv, 'sphere', 'spheres')} of {spheres} read by their materials"
                          + (f", {no_uv} skip them" if no_uv else "")))
    if path and lit and rs.sampler in ("stratified", "sobol"):
        unread = [what for what, read in (("which light", st["light_reads_u0"]),
                                          ("where on the light", st["light_reads_u12"])) if not read]
        if st["unread_bsdf_objects"]:
            unread.append(f"which lobe or direction on {_count(st['unread_bsdf_objects'], 'object', 'objects')}")
        if unread:  # listed with the skips: the stratified numbers the path tracer does not form
            steps.append(Step("sample numbers nobody reads", False, "; ".join(unread)))
    steps.append(Step("environment sampling", f["background"] == "envmap",
                      "image environment, importance sampled" if f["background"] == "envmap"
                      else f"{f['background']} background"))
    if not path:
        steps.append(Step("soft shadows", f["soft_shadows"], "area lights" if f["soft_shadows"] else "point-like lights only"))
    dof = f["depth_of_field"]
    steps.append(Step("depth of field", dof, "aperture > 0" if dof else "pinhole camera"))
    steps.append(Step("supersampling", rs.spp > 1, f"{rs.spp} {rs.sampler} samples" if rs.spp > 1 else "1 sample"))
    return steps
