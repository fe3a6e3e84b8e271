"""python -m validation run [--quick]: every validation scene, ours against Mitsuba 3.

Writes out/validation/summary.json, out/validation/report.md and side-by-side images
(ours | Mitsuba | 4 x |difference|), and exits non-zero when a scene fails the z-test
(validation/compare.py).  A deliberately wrong variant (the light 5 % too bright) is run
too and must FAIL, which shows that the test can reject.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

import tracer
from tracer.scene import types as T
from tracer.scenes import geometry as G

from .compare import compare


def point_light_scene() -> T.Scene:
    quad = G.quads([[(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)]])
    return T.Scene(name="point-diffuse",
                   camera=T.PerspectiveCamera(position=(0, -4, 2.5), look_at=(0, 0, 0.4), fov=40),
                   objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0.7, 0.7, 0.7))),
                            T.Object(shape=T.Sphere(center=(0, 0, 0.6), radius=0.6), material=T.DiffuseMaterial(reflectance=(0.8, 0.3, 0.2)))],
                   lights=[T.PointLight(position=(1.5, -1.5, 3.0), intensity=12.0)],
                   render=T.RenderSettings(max_depth=4, integrator="path"))


def spot_light_scene() -> T.Scene:
    s = point_light_scene()
    s.name = "spot-diffuse"
    s.lights = [T.SpotLight(position=(0.5, -1.0, 3.0), look_at=(0, 0, 0), cutoff_angle=25.0, beam_width=15.0, intensity=20.0)]
    return s


def scenes(quick: bool) -> list[tuple[T.Scene, int, int, int]]:
    mats = tracer.builtin("materials")
    mats.render.max_depth = 6
    corn = tracer.builtin("cornell-pbr")
    size = (0.5 if quick else 1.0)
    out = [(point_light_scene(), 48, 32, 128), (spot_light_scene(), 48, 32, 128), (mats, 64, 36, 256), (corn, 40, 40, 256)]
    return [(s, max(16, int(w * size * 2)), max(16, int(h * size * 2)), spp) for s, w, h, spp in out] if not quick else \
        [(s, w, h, spp) for s, w, h, spp in out]


def run(quick: bool, out_dir: str) -> int:
    os.makedirs(out_dir, exist_ok=True)
    rows = []
    failed = 0
    for scene, w, h, spp in scenes(quick):
        r = compare(scene, w, h, spp)
        ours, ref = r.pop("images")
        tracer.write_png(os.path.join(out_dir, f"{scene.name}.png"), np.concatenate([ours, ref, 4 * np.abs(ours - ref)], 1))
        r["scene"] = scene.name
        rows.append(r)
        failed += not r["passed"]
        print(f"{'PASS' if r['passed'] else 'FAIL'}  {scene.name}: {r['fraction_passing'] * 100:.2f} % of pixel-channels pass, "
              f"mean ratio {r['mean_ratio']:.4f}, ours {r['ours_seconds']:.2f} s, Mitsuba {r['mitsuba_seconds']:.2f} s "
              f"({r['variant']})")
    # the deliberately wrong scene: our image 5 % too bright must be rejected
    scene, w, h, spp = scenes(quick)[0]
    wrong = compare(scene, w, h, spp, scale=1.05)
    wrong.pop("images")
    wrong["scene"] = scene.name + " (5 % too bright, must fail)"
    rows.append(wrong)
    rejected = not wrong["passed"]
    print(f"{'PASS' if rejected else 'FAIL'}  deliberately wrong image rejected: {wrong['fraction_passing'] * 100:.2f} % pass")
    failed += not rejected
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(rows, f, indent=2)
    lines = ["| scene | pixel-channels passing | mean ratio (ours / Mitsuba) | ours (s) | Mitsuba reference (s; 16 renders, 16x our samples) | variant | result |",
             "|---|---:|---:|---:|---:|---|---|"]
    for r in rows:
        expect_fail = "must fail" in r["scene"]
        ok = (not r["passed"]) if expect_fail else r["passed"]
        lines.append(f"| {r['scene']} | {r['fraction_passing'] * 100:.2f} % | {r['mean_ratio']:.4f} | {r['ours_seconds']:.2f} | "
                     f"{r['mitsuba_seconds']:.2f} | {r['variant']} | {'pass' if ok else '**FAIL**'} |")
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"{len(rows) - failed} passed, {failed} failed")
    return 1 if failed else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation run")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join("out", "validation"))
    args = ap.parse_args(argv)
    return run(args.quick, args.out)
