"""python -m validation run [--quick]: every validation scene, ours against Mitsuba 3.

Writes out/validation/summary.json, out/validation/report.md and side-by-side images
(ours | Mitsuba | 4 x |difference|), and exits non-zero when a scene fails the z-test
(validation/compare.py).  A deliberately wrong variant (our image of the first scene 5 %
too bright, scored against the same reference) must FAIL, which shows that the test can
reject.  With --cluster ADDRESS each scene's comparison is a Dask task and each Mitsuba
reference run of a scene whose reference is not cached is a task of its own.
"""
from __future__ import annotations

import argparse
import json
import os

import numpy as np

import tracer
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G

from .compare import compare, score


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


def mesh_scene() -> T.Scene:
    """Mesh-heavy: a 50k-triangle torus knot with smooth normals, rough metal, over a floor."""
    knot = G.knot_for_triangles(50_000, radius=1.0, tube=0.22)
    quad = G.quads([[(-4, -4, -0.45), (4, -4, -0.45), (4, 4, -0.45), (-4, 4, -0.45)]])
    return T.Scene(name="knot-mesh",
                   camera=T.PerspectiveCamera(position=(0.0, -3.6, 2.0), look_at=(0.0, 0.0, 0.1), fov=45.0),
                   background=T.ConstantBackground(color=(0.4, 0.45, 0.55)),
                   objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5))),
                            T.Object(shape=T.Mesh(data=knot, smooth=True),
                                     material=T.RoughConductorMaterial(alpha=0.2, eta=(0.2, 0.92, 1.1), k=(3.9, 2.45, 2.14)))],
                   lights=[T.DirectionalLight(direction=(-0.3, 0.5, -0.8), irradiance=2.0)],
                   render=T.RenderSettings(max_depth=5, integrator="path"))


def envmap_scene() -> T.Scene:
    """An image environment (importance-sampled): a sky with a sun and a coloured band, rotated,
    lighting diffuse, rough-metal and glass spheres on a floor, no other light."""
    h, w = 64, 128
    y, x = np.mgrid[0:h, 0:w]
    sun = 400.0 * np.exp(-((x - 40) ** 2 + (y - 14) ** 2) / (2 * 1.5 ** 2))
    band = np.exp(-((y - 38) ** 2) / (2 * 3.0 ** 2))
    sky = 0.3 + 0.2 * np.cos(np.pi * y / h)
    img = (sky[..., None] * (0.5, 0.7, 1.0) + sun[..., None] * (1.0, 0.9, 0.7) + band[..., None] * (0.8, 0.3, 0.1))
    a = np.radians(35.0)
    R = np.eye(4)
    R[:3, :3] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]   # Mitsuba's +Y up tilted to +Z-ish
    quad = G.quads([[(-6, -6, 0.0), (6, -6, 0.0), (6, 6, 0.0), (-6, 6, 0.0)]])
    return T.Scene(name="envmap-spheres",
                   camera=T.PerspectiveCamera(position=(0.0, -5.0, 2.0), look_at=(0.0, 0.0, 0.6), fov=40.0),
                   background=T.EnvmapBackground(pixels=img.astype(np.float32), layout="mitsuba", to_world=tuple(R.ravel())),
                   objects=[T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5))),
                            T.Object(shape=T.Sphere(center=(-1.3, 0, 0.6), radius=0.6),
                                     material=T.DiffuseMaterial(reflectance=(0.8, 0.3, 0.2))),
                            T.Object(shape=T.Sphere(center=(0.0, 0.4, 0.6), radius=0.6),
                                     material=T.RoughConductorMaterial(alpha=0.15, eta=(0.2, 0.92, 1.1), k=(3.9, 2.45, 2.14))),
                            T.Object(shape=T.Sphere(center=(1.3, 0, 0.6), radius=0.6), material=T.DielectricMaterial())],
                   render=T.RenderSettings(max_depth=6, integrator="path"))


def coated_scene() -> T.Scene:
    """The coated and rough materials: smooth and rough plastic, rough glass, Beckmann metal,
    a diffuse / rough-metal blend, on a floor under a sky and a point light."""
    quad = G.quads([[(-5, -5, 0.0), (5, -5, 0.0), (5, 5, 0.0), (-5, 5, 0.0)]])
    mats = [T.PlasticMaterial(diffuse_reflectance=(0.1, 0.27, 0.36), int_ior=1.9),
            T.RoughPlasticMaterial(alpha=0.15, distribution="beckmann", diffuse_reflectance=(0.6, 0.3, 0.1), nonlinear=True),
            T.RoughDielectricMaterial(alpha=0.2, int_ior=1.5),
            T.RoughConductorMaterial(alpha=0.25, distribution="beckmann", eta=(0.2, 0.92, 1.1), k=(3.9, 2.45, 2.14)),
            T.BlendMaterial(weight=0.35, a=T.DiffuseMaterial(reflectance=(0.2, 0.5, 0.2)),
                            b=T.RoughConductorMaterial(alpha=0.2, eta=(0.2, 0.92, 1.1), k=(3.9, 2.45, 2.14)))]
    objs = [T.Object(shape=T.Mesh(data=quad, smooth=False), material=T.DiffuseMaterial(reflectance=(0.5, 0.5, 0.5)))]
    objs += [T.Object(shape=T.Sphere(center=(-2.2 + 1.1 * i, 0, 0.5), radius=0.5), material=m) for i, m in enumerate(mats)]
    return T.Scene(name="coated-rough", camera=T.PerspectiveCamera(position=(0, -5, 2), look_at=(0, 0, 0.45), fov=52),
                   background=T.ConstantBackground(color=(0.5, 0.6, 0.8)), objects=objs,
                   lights=[T.PointLight(position=(2.0, -3.0, 4.0), intensity=40.0)],
                   render=T.RenderSettings(max_depth=6, integrator="path"))


def implicit_scene() -> T.Scene:
    """The shapes Mitsuba lacks, rendered by sphere tracing and ray marching here and as
    tessellated meshes there (validation/mitsuba/tessellate.py): a smooth blend of a sphere
    and a torus with a box cut away (rough metal), beside an fBm height field (diffuse),
    under a point light and a sky."""
    import tracer.sdf as S
    blob = S.subtraction(S.smooth_union(S.sphere(0.45), S.torus(0.55, 0.14).translate(0, 0, -0.15), k=0.15),
                         S.box((0.3, 0.3, 0.3)).translate(0.35, -0.35, 0.35))
    M = np.eye(4)
    M[:3, 3] = (-0.7, 0.3, 0.55)
    H = np.eye(4)
    H[:3, 3] = (0.0, 0.8, 0.0)
    return T.Scene(name="implicit-shapes",
                   camera=T.PerspectiveCamera(position=(0.0, -3.8, 2.2), look_at=(0.0, 0.3, 0.3), fov=45.0),
                   background=T.ConstantBackground(color=(0.35, 0.4, 0.5)),
                   objects=[T.Object(shape=T.Heightfield(size=(5.0, 4.0), function="fbm", height=0.35, frequency=0.7,
                                                         octaves=4, method="safe"),
                                     material=T.DiffuseMaterial(reflectance=(0.45, 0.5, 0.35)), transform=tuple(H.ravel())),
                            T.Object(shape=T.Sdf(root=blob),
                                     material=T.RoughConductorMaterial(alpha=0.2, eta=(0.2, 0.92, 1.1), k=(3.9, 2.45, 2.14)),
                                     transform=tuple(M.ravel()))],
                   lights=[T.PointLight(position=(1.5, -2.0, 3.5), intensity=25.0)],
                   render=T.RenderSettings(max_depth=4, integrator="path"))


def blender_scene(name: str) -> T.Scene | None:
    """A committed blender_scenes/<name>.blend through the add-on's exporter (the Blender data
    path: .blend -> exporter -> scene format -> tracer, and -> converter -> Mitsuba); None where
    bpy is not installed."""
    try:
        import bpy
    except ImportError:
        return None
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    import sys
    sys.path.insert(0, root)
    import addon
    from addon.exporter import export_scene
    bpy.ops.wm.open_mainfile(filepath=os.path.join(root, "blender_scenes", f"{name}.blend"))
    addon.register()
    try:
        scene, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    finally:
        addon.unregister()
        bpy.ops.wm.read_factory_settings(use_empty=True)     # leave no file open behind us
    scene.name = f"blender-{name}"
    scene.render.integrator, scene.render.max_depth = "path", 8
    # Mitsuba has no Blackman-Harris filter (the add-on's default, as Cycles'): both render with
    # Mitsuba's box here
    scene.render.pixel_filter = "box"
    # and Mitsuba's emitters are surfaces, so the exported (transparent) lights become
    # opaque emitters for this comparison; the add-on's tests judge the transparent ones by Cycles
    for o in scene.objects:
        if o.emitter is not None:
            o.emitter.transparent = False
    return scene


def _renamed(scene: T.Scene, name: str) -> T.Scene:
    import copy
    s = copy.copy(scene)
    s.name = name
    return s


def scenes(quick: bool) -> list[tuple[T.Scene, int, int, int, str]]:
    """(scene, width, height, spp, integrator): our path tracer against Mitsuba's path, and our
    whitted against the Whitted reference integrator written for Mitsuba (mitsuba/whitted.py)."""
    mats = tracer.builtin("materials")
    mats.render.max_depth = 6
    corn = tracer.builtin("cornell-pbr")
    whitted = tracer.builtin("materials")
    whitted.name, whitted.render.max_depth = "materials-whitted", 6
    scale = 1 if quick else 2    # the full run doubles the image sizes
    out = [(point_light_scene(), 48, 32, 128), (spot_light_scene(), 48, 32, 128), (mats, 64, 36, 256), (corn, 40, 40, 256),
           (mesh_scene(), 48, 32, 128), (envmap_scene(), 48, 32, 256),
           (coated_scene(), 64, 36, 256), (implicit_scene(), 48, 32, 256)]
    blend = blender_scene("cornell")
    if blend is not None:
        out.append((blend, 40, 40, 256))
    # our whitted against the Whitted reference integrator on the scenes where both follow the same
    # rule (NEE at smooth lobes, recursion through purely specular ones): not coated-rough (ours
    # also follows a plastic's coat mirror, the reference does not: it recurses only through
    # materials whose lobes are all delta), not blender-cornell (the same box as cornell-pbr)
    # nor implicit-shapes (tessellation: judged by path already)
    whitted_too = {"point-diffuse", "spot-diffuse", "cornell-pbr", "knot-mesh", "envmap-spheres"}
    paths = [(s, w * scale, h * scale, spp, "path") for s, w, h, spp in out]
    # 512 spp for every whitted scene: light sampling on glossy lobes under an environment is
    # heavy-tailed, and the z-test wants a mean close to normal (tests/test_validation.py)
    whitteds = [(_renamed(s, s.name + "-whitted"), w, h, 512, "whitted") for s, w, h, _, _ in paths
                if s.name in whitted_too]
    return paths + [(whitted, 48 * scale, 27 * scale, 512, "whitted")] + whitteds


def _compare_on_worker(scene: T.Scene, w: int, h: int, spp: int, integrator: str) -> dict:
    from distributed import worker_client
    with worker_client() as client:    # the reference runs become tasks of their own
        return compare(scene, w, h, spp, client=client, integrator=integrator)


def run(quick: bool, out_dir: str, cluster: str | None = None) -> int:
    os.makedirs(out_dir, exist_ok=True)
    rows = []
    failed = 0
    items = scenes(quick)
    if cluster:
        from tracer.cluster import close_client, client_for
        client = client_for(cluster)
        try:
            results = client.gather([client.submit(_compare_on_worker, s, w, h, spp, integ, pure=False)
                                     for s, w, h, spp, integ in items])
        finally:
            close_client(client)
    else:
        results = (compare(s, w, h, spp, integrator=integ) for s, w, h, spp, integ in items)
    raws = []
    for (scene, w, h, spp, _), r in zip(items, results):
        ours, ref = r.pop("images")
        raws.append(r.pop("raw"))
        tracer.write_png(os.path.join(out_dir, f"{scene.name}.png"), np.concatenate([ours, ref, 4 * np.abs(ours - ref)], 1))
        r["scene"] = scene.name
        rows.append(r)
        failed += not r["passed"]
        print(f"{'PASS' if r['passed'] else 'FAIL'}  {scene.name}: {r['fraction_passing'] * 100:.2f} % of pixel-channels pass, "
              f"mean ratio {r['mean_ratio']:.4f}, ours {r['ours_seconds']:.2f} s, Mitsuba {r['mitsuba_seconds']:.2f} s "
              f"({r['variant']})")
    # the deliberately wrong image: ours 5 % too bright, against the same reference, must be rejected
    wrong = dict(rows[0], **score(raws[0], scale=1.05))
    wrong["scene"] = items[0][0].name + " (5 % too bright, must fail)"
    rows.append(wrong)
    rejected = not wrong["passed"]
    print(f"{'PASS' if rejected else 'FAIL'}  deliberately wrong image rejected: {wrong['fraction_passing'] * 100:.2f} % pass")
    failed += not rejected
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(rows, f, indent=2)
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write(report_markdown(rows))
    write_html(rows, out_dir)
    print(f"{len(rows) - failed} passed, {failed} failed")
    return 1 if failed else 0


def report_markdown(rows: list[dict]) -> str:
    """report.md from summary.json's rows (tests/test_docs_fresh.py checks the committed pair)."""
    lines = ["| scene | integrator | pixel-channels passing | mean ratio | relMSE (eps 0.01) | relMSE, reference variance removed | "
             "FLIP | CIEDE2000 mean / p99 | ours (s) | Mitsuba reference (s; 16 renders, 16x our samples) | variant | "
             "tessellated for Mitsuba (triangles, largest error) | result |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|"]
    fmt = lambda v, f: "n/a" if v is None else format(v, f)
    tess = lambda r: "; ".join(f"{t['shape']} {t['triangles']}, {t['error']:.1e} m" for t in r.get("tessellation") or [])
    for r in rows:
        expect_fail = "must fail" in r["scene"]
        ok = (not r["passed"]) if expect_fail else r["passed"]
        lines.append(f"| {r['scene']} | {r.get('integrator', 'path')} | {r['fraction_passing'] * 100:.2f} % | {r['mean_ratio']:.4f} | {r['relmse']:.2e} | "
                     f"{r['relmse_corrected']:.2e} | {fmt(r.get('flip'), '.4f')} | {fmt(r.get('ciede2000_mean'), '.2f')} / "
                     f"{fmt(r.get('ciede2000_p99'), '.2f')} | {r['ours_seconds']:.2f} | {r['mitsuba_seconds']:.2f} | "
                     f"{r['variant']} | {tess(r)} | {'pass' if ok else '**FAIL**'} |")
    return "\n".join(lines) + "\n"


def write_html(rows: list[dict], out_dir: str) -> None:
    """report.html: the metrics table and, per scene, ours | Mitsuba | 4 x |difference|."""
    import html
    cells = ["scene", "integrator", "fraction_passing", "mean_ratio", "relmse", "relmse_corrected", "flip", "ciede2000_mean",
             "ciede2000_p99", "ours_seconds", "mitsuba_seconds", "variant", "passed"]
    out = ["<!doctype html><meta charset=utf-8><title>tracer vs Mitsuba 3</title>",
           "<style>body{font-family:sans-serif}td,th{padding:2px 8px;border-bottom:1px solid #ccc}"
           "img{image-rendering:pixelated;width:720px}</style>",
           "<h1>tracer against Mitsuba 3</h1><p>Per-pixel z-test with the Sidak correction (Mitsuba's render-test "
           "rule); images: ours | Mitsuba | 4 x |difference|.</p><table><tr>"
           + "".join(f"<th>{c}</th>" for c in cells) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(r.get(c)))}</td>" for c in cells) + "</tr>")
    out.append("</table>")
    for r in rows:
        if "must fail" in r["scene"]:
            continue
        out.append(f"<h2>{html.escape(r['scene'])}</h2><img src='{html.escape(r['scene'])}.png'>")
    with open(os.path.join(out_dir, "report.html"), "w") as f:
        f.write("\n".join(out))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation run")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join("out", "validation"))
    ap.add_argument("--cluster", metavar="ADDRESS", help="farm the comparisons out to a Dask cluster "
                    "(tcp://host:8786, or local:N)")
    args = ap.parse_args(argv)
    return run(args.quick, args.out, args.cluster)
