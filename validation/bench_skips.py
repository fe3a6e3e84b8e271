"""What each acceleration-structure skip buys, on against off, in one run on this machine.

    python -m validation bench skips [--quick] [--out docs/benchmarks]

For every validation scene, rendered at its validation size and sample count on 2 threads:
  - the world mesh (compile_scene(flatten=True), the default): the mesh objects that are the
    only users of their mesh in one world-space BVH, against one BVH per mesh under a top-level
    tree (flatten=False);
  - direct testing (direct_limit=4, the default): a scene of four or fewer bounded objects
    tests them one by one, against always walking the top-level tree (direct_limit=0);
  - sphere uv (skip_uv=True, the default): spheres whose material reads no texture coordinates or
    tangents skip their atan2 and acos, against computing them at every hit (skip_uv=False);
  - unread numbers (skip_unread=True, the default): the path tracer forms no stratified number
    that a bounce's light or material does not read, against forming all (skip_unread=False);
  - in scenes with height fields (the implicit validation scene, safe march; the built-in terrain,
    the lecture's adaptive march), the min-max pyramid that skips the stretches of a ray above
    or below the field (skip_empty) and the checked stretched steps of the safe march
    (over_relaxation), each against the march without it (the other left on).
Only the scenes where a skip changes the structure are timed for it (tracer info prints the
structure). Each pair is timed alternately, the fastest of five runs kept (the machine is
shared). The images are compared too: the direct test finds exactly the same hits, and the uv skip
leaves every value a material reads as it was, as do the unread numbers (their random numbers
are still drawn), so their images are bit-identical; the world mesh rounds the world-space vertices to float, so a few paths take
another turn and the image differs by noise; its mean ratio and the fraction of identical pixels
are reported.
"""
from __future__ import annotations

import argparse
import json
import os
from dataclasses import replace

import numpy as np

import tracer
from tracer.scene import types as T

from .run import scenes as validation_scenes
from .timing import fastest_alternating


def with_heightfields(scene, **kw):
    """The scene with every height field's settings changed by kw."""
    return replace(scene, objects=[replace(o, shape=replace(o.shape, **kw)) if isinstance(o.shape, T.Heightfield)
                                   else o for o in scene.objects])


def pair(scene, w, h, spp, integ, on: dict, off: dict, reps: int, scene_off=None) -> dict:
    c_on, c_off = tracer.compile_scene(scene, **on), tracer.compile_scene(scene_off or scene, **off)
    render = lambda c: tracer.render(c, width=w, height=h, spp=spp, integrator=integ, threads=2).image
    (t_on, t_off), (img_on, img_off) = fastest_alternating([lambda: render(c_on), lambda: render(c_off)], reps)
    return {"on_s": t_on, "off_s": t_off, "speedup": t_off / t_on,
            "identical_pixels": float(np.mean(np.all(img_on == img_off, axis=2))),
            "mean_ratio": float(img_on.mean() / max(img_off.mean(), 1e-30)),
            "structure_on": c_on.stats(), "structure_off": c_off.stats()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench skips")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks"))
    args = ap.parse_args(argv)
    reps = 2 if args.quick else 5
    rows = []
    # the validation scenes, and the built-in terrain: a height field marched the lecture's
    # (adaptive) way, where the pyramid must leave the image bit-identical
    terrain_scene = tracer.builtin("terrain")
    terrain = (terrain_scene, 160 if args.quick else 320, 90 if args.quick else 180, 2,
               terrain_scene.render.integrator)
    for scene, w, h, spp, integ in list(validation_scenes(quick=args.quick)) + [terrain]:
        st = tracer.compile_scene(scene).stats()
        if st["world_objects"]:
            r = pair(scene, w, h, spp, integ, {}, {"flatten": False}, reps)
            rows.append(dict(r, scene=scene.name, skip="world mesh"))
        if st["bounded_objects"] and not st["top_level_bvh"]:
            r = pair(scene, w, h, spp, integ, {}, {"direct_limit": 0}, reps)
            rows.append(dict(r, scene=scene.name, skip="direct objects"))
        if st["uv_skipped"]:
            r = pair(scene, w, h, spp, integ, {}, {"skip_uv": False}, reps)
            rows.append(dict(r, scene=scene.name, skip="sphere uv"))
        unread = not (st["light_reads_u0"] and st["light_reads_u12"]) or st["unread_bsdf_objects"] > 0
        if integ == "path" and scene.render.sampler in ("stratified", "sobol") and unread:
            r = pair(scene, w, h, spp, integ, {}, {"skip_unread": False}, reps)
            rows.append(dict(r, scene=scene.name, skip="unread numbers"))
        if any(isinstance(o.shape, T.Heightfield) for o in scene.objects):
            for skip, kw in (("height-field pyramid", {"skip_empty": False}),
                             ("stretched steps", {"over_relaxation": 1.0})):
                r = pair(scene, w, h, spp, integ, {}, {}, reps, scene_off=with_heightfields(scene, **kw))
                rows.append(dict(r, scene=scene.name, skip=skip))
    for r in rows:
        print(f"{r['scene']:18s} {r['skip']:15s} on {r['on_s']:.3f} s, off {r['off_s']:.3f} s, speed-up "
              f"{r['speedup']:.2f}x, identical pixels {r['identical_pixels'] * 100:.1f} %, mean ratio {r['mean_ratio']:.5f}",
              flush=True)
    os.makedirs(args.out, exist_ok=True)
    from tracer.atomic import atomic_write_text
    atomic_write_text(os.path.join(args.out, "skips.json"), json.dumps(rows, indent=2))
    lines = ["# Acceleration skips: on against off", "",
             "Generated by `python -m validation bench skips` (method: `validation/bench_skips.py`): each validation "
             "scene at its validation size and sample count, 2 threads, on and off alternately, the fastest of "
             f"{reps} runs each. *world mesh*: mesh objects used once flattened into one world-space BVH, against a "
             "BVH per mesh under a top-level tree. *direct objects*: four or fewer bounded objects tested one by one, "
             "against walking the top-level tree. *sphere uv*: spheres whose material reads no texture coordinates or "
             "tangents skip them, against computing them at every hit. *unread numbers*: the path tracer forms no "
             "stratified number that a bounce's light or material does not read (which light when there is one, "
             "where on a point or spot light, which lobe of a Lambertian), against forming all of them (the random "
             "numbers are drawn either way). *height-field pyramid*: the min-max pyramid that lets the march skip "
             "the stretches of a ray above or below the field, against marching all of it; *stretched steps*: the "
             "safe march's checked over-relaxed steps, against plain Lipschitz steps (both change where the safe "
             "march stops within its threshold, not whether it hits). Identical pixels: the share of pixels "
             "bit-identical between the two images (the direct test, the uv skip and the unread numbers must give 100 %; the world mesh's float-rounded "
             "vertices send a few paths elsewhere, and the safe march stops elsewhere within its threshold, so those "
             "images differ by noise, mean ratio about 1).", "",
             "| scene | skip | on (s) | off (s) | speed-up | identical pixels | mean ratio on / off |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['skip']} | {r['on_s']:.3f} | {r['off_s']:.3f} | {r['speedup']:.2f}x | "
                     f"{r['identical_pixels'] * 100:.1f} % | {r['mean_ratio']:.5f} |")
    atomic_write_text(os.path.join(args.out, "skips.md"), "\n".join(lines) + "\n")
    print("wrote", os.path.join(args.out, "skips.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
