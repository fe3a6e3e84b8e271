"""The Rendered viewport and F12 in Blender: the Tracer engine's viewport latencies, and F12 beside Cycles.

    python -m validation bench viewport [--scenes NAMES] [--size 640x360] [--out docs/benchmarks]
    python -m validation bench blender  (the same)

Blender's factory scene, every blender_scenes/ file and the export bench's 10,000 Geometry Nodes
instances (the viewport target: its first image under 1 s), headless through bpy, the add-on's viewport
session (addon/viewport.py) driven as the engine's view_update and view_draw drive it, at a
viewport of SIZE pixels with the scene's camera:

- export: the first view_update's export (ViewportExport.export, its mesh cache empty);
- first image: from handing the export and the view to the session until its first image (the
  scene's digest and compile, the quarter-resolution pass) is published; target < 0.3 s;
- 1 spp, 16 spp: until the full-resolution image of that many samples is published;
- edit: a material's colour changed, exported in the depsgraph update that follows (as view_update
  gets it: the meshes come from the cache), and the time from handing that export in until the
  restarted first image; target < 0.1 s for the restart (the export is its own column);
- selection: selecting another object (an update that changes nothing rendered): whether the
  session adopted the export without restarting;
- pass noise: the relMSE of the first 4 and 16 of 64 samples, the multi-jittered pattern's over
  the Sobol' sampler's (which the viewport's passes use);
- F12: `bpy.ops.render.render` with Cycles (CPU, 2 threads, no denoising, no adaptive sampling,
  Blackman-Harris 1.5, 16 spp, at the viewport's size, 6 bounces) and then with the Tracer
  engine on the same settings (it reads Cycles' Light Paths; its own progressive passes, 4 by
  default), each whole call (export or sync, render, writing the result into Blender), the
  fastest of two; then both with Denoise on (Open Image Denoise: Cycles' own, ours tracer.denoise).

Cycles' viewport cannot run headless (it needs Blender's window and GPU context), so its viewport
is not timed here.  Results: OUT/viewport.{json,md}, and the table in docs/addon.md (the add-on
gallery's page, regenerated from its own JSON and this one's).
"""
from __future__ import annotations

import argparse
import json
import os
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLEND_DIR = os.path.join(ROOT, "blender_scenes")
F12_SPP = 16
VIEWPORT_SPP = 16
TARGET_FIRST, TARGET_RESTART = 0.3, 0.1
TARGET_FIRST_INSTANCES = 1.0     # the many-instance scene's (the issue's: its first viewport pass within 1 s)


def first_target(row: dict) -> float:
    return TARGET_FIRST_INSTANCES if row["scene"].startswith("instances_") else TARGET_FIRST


def entered(row: dict) -> float:
    """Seconds from entering Rendered mode to the first image: the export, then the hand-in's first image."""
    return row["export_s"] + row["first_image_s"]


INSTANCES = 10_000   # the Geometry Nodes scene of the export bench (validation/bench_blender_export.py)


def scene_list():
    return [("factory", None)] + [(f[:-len(".blend")], os.path.join(BLEND_DIR, f))
                                  for f in sorted(os.listdir(BLEND_DIR)) if f.endswith(".blend")] + \
        [(f"instances_{INSTANCES // 1000}k", INSTANCES)]


def _open(path):
    import bpy
    import addon
    if path is None:
        bpy.ops.wm.read_factory_settings(use_empty=False)
    elif isinstance(path, int):       # that many Geometry Nodes instances, their material one to edit
        from .bench_blender_export import _scene
        _scene(path)
        mat = bpy.data.materials.new("Spheres")
        mat.use_nodes = True
        # instances keep their own geometry's materials (not the instancer's): a Set Material node
        ng = bpy.data.node_groups["inst"]
        sphere = next(n for n in ng.nodes if n.bl_idname == "GeometryNodeMeshUVSphere")
        place = next(n for n in ng.nodes if n.bl_idname == "GeometryNodeInstanceOnPoints")
        setmat = ng.nodes.new("GeometryNodeSetMaterial")
        setmat.inputs["Material"].default_value = mat
        ng.links.new(sphere.outputs["Mesh"], setmat.inputs["Geometry"])
        ng.links.new(setmat.outputs["Geometry"], place.inputs["Instance"])
    else:
        bpy.ops.wm.open_mainfile(filepath=path)
    addon.register()
    sc = bpy.context.scene
    sc.render.engine = "TRACER"
    return sc


def _colour_input(sc):
    """A colour input of a material the scene's objects use (Base Color or Color), or of one a
    Geometry Nodes tree sets on its instances."""
    import bpy
    used = [slot.material for ob in sc.objects for slot in getattr(ob, "material_slots", ())]
    for m in used + [m for m in bpy.data.materials if m.users and m not in used]:
        if m is None or not m.use_nodes:
            continue
        for node in m.node_tree.nodes:
            for name in ("Base Color", "Color"):
                sock = node.inputs.get(name)
                if sock is not None and not sock.is_linked and hasattr(sock, "default_value"):
                    return sock
    return None


def export_on_update(edit, exp):
    """Make the edit and export in the depsgraph update that follows it, as view_update does (a
    depsgraph lists its updates only while its update handlers run): (the scene, the export's
    seconds, [(the updated datablock's type, whether its geometry changed)]); (None, 0, []) when
    the edit caused no update."""
    import bpy
    out = []

    def handler(scene, depsgraph):
        t0 = time.perf_counter()
        s, _ = exp.export(depsgraph)
        out.append((s, time.perf_counter() - t0,
                    [(type(u.id).__name__, u.is_updated_geometry) for u in depsgraph.updates]))
    bpy.app.handlers.depsgraph_update_post.append(handler)
    try:
        edit()
        bpy.context.evaluated_depsgraph_get()
    finally:
        bpy.app.handlers.depsgraph_update_post.remove(handler)
    return out[-1] if out else (None, 0.0, [])


def _first_of(session, gen_after: int, what=None, timeout=120.0):
    """Seconds (since the hand-in) of the first image of a generation after gen_after (or of the
    image called `what`)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for g, w, t in list(session.timings):
            if g > gen_after and (what is None or w == what):
                return t
        if session.error:
            raise RuntimeError(session.error)
        time.sleep(0.001)
    raise TimeoutError(f"no image {what or ''} within {timeout} s")


def _f12(reps: int = 2) -> float:
    """The fastest of reps whole F12 calls (bpy.ops.render.render) of the scene's engine."""
    import bpy
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        bpy.ops.render.render()
        best = min(best, time.perf_counter() - t0)
    return best


PASS_SIZE = (160, 90)
PASS_TOTAL = 64            # the add-on's default Viewport Samples
PASS_PREFIXES = (4, 16)
PASS_SEEDS = 3


def pass_noise(scene) -> dict:
    """relMSE of the first 4 and 16 of 64 samples (against a 512-spp render), the multi-jittered
    pattern's over the Sobol' sampler's, the mean of PASS_SEEDS seeds each, at PASS_SIZE."""
    import numpy as np
    import tracer
    c = tracer.compile_scene(scene)
    w, h = PASS_SIZE
    ref = tracer.render(c, width=w, height=h, spp=512, sampler="sobol", seed=99, threads=2).image
    rel = lambda x: float(np.mean((x - ref) ** 2 / (ref ** 2 + 1e-2)))
    out = {}
    for n in PASS_PREFIXES:
        err = {s: np.mean([rel(tracer.render(c, width=w, height=h, spp=PASS_TOTAL, sample_range=(0, n), sampler=s,
                                             seed=k, threads=2).image) for k in range(PASS_SEEDS)])
               for s in ("stratified", "sobol")}
        out[f"pass{n}_stratified_over_sobol"] = float(err["stratified"] / err["sobol"])
    return out


def bench_scene(name: str, path, width: int, height: int) -> dict:
    import bpy
    import addon
    from addon import viewport
    from addon.exporter import ExportContext, export_camera
    from . import cycles
    row = {"scene": name}
    sc = _open(path)
    try:
        exp = viewport.ViewportExport()
        dg = bpy.context.evaluated_depsgraph_get()
        t0 = time.perf_counter()
        scene, ctx = exp.export(dg)
        row["export_s"] = time.perf_counter() - t0
        camera = export_camera(ExportContext(), sc.camera.evaluated_get(dg), width, height)
        session = viewport.ViewportSession(threads=2)
        try:
            session.set_scene(scene, VIEWPORT_SPP)
            session.set_view(width, height, camera)
            row["first_image_s"] = _first_of(session, 0)
            row["one_spp_s"] = _first_of(session, 0, "1 spp")
            row[f"spp{VIEWPORT_SPP}_s"] = _first_of(session, 0, f"{VIEWPORT_SPP} spp")
            session.wait(120)
            sock = _colour_input(sc)
            if sock is not None:
                gen = session.generation
                old = tuple(sock.default_value)

                def recolour():
                    sock.default_value = (0.9, 0.3, 0.1, 1.0) if old[:3] != (0.9, 0.3, 0.1) else (0.2, 0.6, 0.9, 1.0)
                edited, row["edit_export_s"], _ = export_on_update(recolour, exp)
                if edited is None:
                    raise RuntimeError(f"{name}: the colour edit caused no depsgraph update")
                session.set_scene(edited, VIEWPORT_SPP)
                row["restart_s"] = _first_of(session, gen)
                session.wait(120)
            adopted = session.adopted
            others = [o for o in sc.objects if o.type == "MESH"]
            if len(others) >= 1:
                def select():
                    for o in sc.objects:
                        o.select_set(False)
                    others[-1].select_set(True)
                    bpy.context.view_layer.objects.active = others[-1]
                selected, row["select_export_s"], _ = export_on_update(select, exp)
                if selected is not None:
                    gen = session.generation
                    session.set_scene(selected, VIEWPORT_SPP)
                    session.wait(60)
                    row["select_adopted"] = session.adopted > adopted and session.generation == gen
        finally:
            session.stop()
        # the passes' noise, our two stratifying samplers: each pass shows a prefix of the viewport's
        # samples, which the multi-jittered pattern stratifies only once all are in
        row.update(pass_noise(scene))
        # F12 side by side: Cycles set up first (its Light Paths are then ours too), the same
        # resolution, samples and filter
        row["f12_size"] = [width, height]
        cycles.configure(sc, width, height, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
        sc.cycles.samples = F12_SPP
        row["f12_cycles_s"] = _f12()
        sc.render.engine = "TRACER"
        sc.tracer.spp, sc.tracer.use_denoising, sc.tracer.pixel_filter, sc.tracer.filter_width = \
            F12_SPP, False, "BLACKMAN_HARRIS", 1.5
        row["f12_ours_s"] = _f12()
        # and both denoised (Open Image Denoise on each side, fed each renderer's albedo and normal)
        sc.render.engine = "CYCLES"
        sc.cycles.use_denoising, sc.cycles.denoiser = True, "OPENIMAGEDENOISE"
        row["f12_cycles_denoised_s"] = _f12()
        sc.render.engine = "TRACER"
        sc.tracer.use_denoising = True
        row["f12_ours_denoised_s"] = _f12()
    finally:
        addon.unregister()
    return row


def denoised(r: dict) -> str:
    if "f12_ours_denoised_s" not in r:
        return "-"
    return f"{r['f12_ours_denoised_s'] / r['f12_cycles_denoised_s']:.2f}"


def markdown(doc: dict) -> str:
    m = doc["machine"]
    w, h = doc["size"]
    lines = ["# The Rendered viewport and F12 in Blender", "",
             f"Generated by `python -m validation bench viewport` (validation/bench_viewport.py) on {m['cpu']}, "
             f"{m['date']}, Blender {m['blender']}, tracer {m['tracer']}: the add-on's viewport session at "
             f"{w}x{h} pixels ({doc['viewport_spp']} samples, 2 threads), driven as view_update and view_draw drive "
             "it; seconds from handing in the export and the view. Targets: from entering Rendered mode (the "
             f"export and the first image) < {TARGET_FIRST} s ({TARGET_FIRST_INSTANCES} s for the instances), an "
             f"edit's restart < {TARGET_RESTART} s. F12: `bpy.ops.render.render`, whole calls, "
             f"{doc['f12_spp']} spp at {w}x{h}, the same filter and Light Paths, Cycles on the CPU without "
             "adaptive sampling, without denoising and then both denoised (Open Image Denoise, each fed its "
             "renderer's albedo and normal). Cycles' viewport needs Blender's window and is not timed.", "",
             "| scene | export s | first image s | export + first image s | 1 spp s | "
             f"{doc['viewport_spp']} spp s | edit: export s | edit: restart s | selection: no restart | "
             "F12 ours s | F12 Cycles s | F12 ours / Cycles | F12 denoised ours / Cycles | "
             "pass noise, multi-jittered / Sobol', 4 of 64 spp | 16 of 64 spp |",
             "|---|---:|---:|---:|---:|---:|---:|---:|:---:|---:|---:|---:|---:|---:|---:|"]
    f = lambda r, k: f"{r[k]:.3f}" if k in r else "-"
    for r in doc["rows"]:
        first = f"{entered(r):.3f}" + ("" if entered(r) < first_target(r) else " **(over)**")
        restart = "-" if "restart_s" not in r else \
            f(r, "restart_s") + ("" if r["restart_s"] < TARGET_RESTART else " **(over)**")
        adopted = {True: "yes", False: "**no**"}.get(r.get("select_adopted"), "-")
        lines.append(f"| {r['scene']} | {f(r, 'export_s')} | {f(r, 'first_image_s')} | {first} | {f(r, 'one_spp_s')} | "
                     f"{f(r, 'spp%d_s' % doc['viewport_spp'])} | {f(r, 'edit_export_s')} | {restart} | {adopted} | "
                     f"{f(r, 'f12_ours_s')} | {f(r, 'f12_cycles_s')} | {r['f12_ours_s'] / r['f12_cycles_s']:.2f} | "
                     f"{denoised(r)} | "
                     f"{r['pass4_stratified_over_sobol']:.2f} | {r['pass16_stratified_over_sobol']:.2f} |")
    rows = doc["rows"]
    met_first = sum(entered(r) < first_target(r) for r in rows)
    with_edit = [r for r in rows if "restart_s" in r]
    met_restart = sum(r["restart_s"] < TARGET_RESTART for r in with_edit)
    lines += ["", f"From entering Rendered mode to the first image within its target: {met_first} of {len(rows)} "
              f"scenes; an edit's restart under "
              f"{TARGET_RESTART} s: {met_restart} of {len(with_edit)}.", "",
              f"The viewport's passes draw from the Sobol' sampler (addon/viewport.py, viewport_sampler): each pass "
              f"shows the first samples of the viewport's count, which the multi-jittered pattern (F12's default, "
              f"the better one for a finished image) stratifies only once all are in. The last two columns: relMSE "
              f"of the first 4 and 16 of {PASS_TOTAL} samples at {PASS_SIZE[0]}x{PASS_SIZE[1]} against a 512-spp "
              f"render, the mean of {PASS_SEEDS} seeds, multi-jittered over Sobol' (> 1: Sobol' less noisy)."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation bench viewport")
    ap.add_argument("--scenes", default="", help="comma-separated names (factory and the blender_scenes/ files)")
    ap.add_argument("--size", default="640x360", help="the viewport's pixels, WxH")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "benchmarks"))
    a = ap.parse_args(argv)
    import bpy
    import tracer
    from .timing import cpu_name
    w, h = (int(v) for v in a.size.lower().split("x"))
    wanted = {s for s in a.scenes.split(",") if s}
    rows = []
    for name, path in scene_list():
        if wanted and name not in wanted:
            continue
        r = bench_scene(name, path, w, h)
        rows.append(r)
        print(f"{name:13s} export {r['export_s']:.3f} s, first image {r['first_image_s']:.3f} s, restart "
              f"{r.get('restart_s', float('nan')):.3f} s, F12 ours/Cycles {r['f12_ours_s'] / r['f12_cycles_s']:.2f}",
              flush=True)
    doc = {"size": [w, h], "viewport_spp": VIEWPORT_SPP, "f12_spp": F12_SPP, "rows": rows,
           "machine": {"cpu": cpu_name(), "blender": bpy.app.version_string, "tracer": tracer.__version__,
                       "date": time.strftime("%Y-%m-%d")}}
    from tracer.atomic import atomic_write_text
    os.makedirs(a.out, exist_ok=True)
    atomic_write_text(os.path.join(a.out, "viewport.json"), json.dumps(doc, indent=1))
    atomic_write_text(os.path.join(a.out, "viewport.md"), markdown(doc))
    print("wrote", os.path.join(a.out, "viewport.md"))
    gallery = os.path.join(os.path.dirname(os.path.abspath(a.out)), "addon.json")
    if os.path.exists(gallery):     # the add-on's page carries this table under the gallery's
        from .addon_gallery import markdown as gallery_markdown
        with open(gallery) as f:
            atomic_write_text(os.path.splitext(gallery)[0] + ".md", gallery_markdown(json.load(f), doc))
        print("wrote", os.path.splitext(gallery)[0] + ".md")
    return 0
