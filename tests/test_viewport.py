"""The Rendered viewport (addon/viewport.py), headless through pip bpy: the viewport's camera
from Blender's own matrices, progressive passes that add up to the full render, restarts on a new
view, the incremental export, and the engine's view_update / view_draw wiring."""
from __future__ import annotations

import math
import os
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytestmark = pytest.mark.blender

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
import addon  # noqa: E402
from addon import viewport  # noqa: E402
from addon.exporter import ExportContext, export_camera  # noqa: E402

import tracer  # noqa: E402
from tracer import _core  # noqa: E402
from tracer.render import pack_camera  # noqa: E402


@pytest.fixture
def factory():
    bpy.ops.wm.read_factory_settings(use_empty=False)
    addon.register()
    sc = bpy.context.scene
    sc.render.engine = "TRACER"
    yield sc
    addon.unregister()


def _matrices(cam_obj, w, h):
    dg = bpy.context.evaluated_depsgraph_get()
    P = np.array(cam_obj.calc_matrix_camera(dg, x=w, y=h), np.float64)
    V = np.array(cam_obj.matrix_world.inverted(), np.float64)
    return V, P


def _ray(camera, w, h, x, y):
    o, d, _ = _core.camera_ray(pack_camera(camera, w, h), x, y, 0.5, 0.5)
    return np.array(o), np.array(d)


@pytest.mark.parametrize("kind", ["perspective", "shifted", "portrait", "orthographic"])
def test_the_viewport_camera_sees_what_blenders_projection_shows(factory, kind):
    """camera_from_view from Blender's view and projection matrices (Object.calc_matrix_camera, the
    matrix the viewport draws a camera view with): the eye ray through each point's projected
    position passes through the point, and the camera's rays are the exporter's for the same
    camera (the exporter is checked against Cycles elsewhere)."""
    cam_obj = factory.camera
    cam = cam_obj.data
    w, h = (64, 36) if kind != "portrait" else (30, 50)
    cam.lens = 35.0
    if kind in ("shifted", "portrait"):
        cam.shift_x, cam.shift_y = 0.12, -0.07
    if kind == "orthographic":
        cam.type, cam.ortho_scale = "ORTHO", 6.0
        cam.shift_x, cam.shift_y = -0.1, 0.05
    V, P = _matrices(cam_obj, w, h)
    ours = viewport.camera_from_view(V, P)
    rng = np.random.default_rng(1)
    for X in rng.uniform(-2, 2, (20, 3)):
        clip = P @ V @ np.append(X, 1.0)
        ndc = clip[:2] / clip[3]
        o, d = _ray(ours, w, h, float(ndc[0]), float(ndc[1]))
        t = np.dot(X - o, d)
        assert np.linalg.norm(o + t * d - X) < 1e-5 * max(1.0, abs(t)), (kind, X)
    exported = export_camera(ExportContext(), cam_obj, w, h)
    for x, y in [(0, 0), (1, 1), (-1, 0.5), (0.3, -0.9)]:
        o1, d1 = _ray(ours, w, h, x, y)
        o2, d2 = _ray(exported, w, h, x, y)
        np.testing.assert_allclose(d1, d2, atol=1e-6)
        np.testing.assert_allclose(o1, o2, atol=1e-5)


def _until(cond, timeout=60.0):
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.002)


def _small_scene():
    s = tracer.builtin("cornell")
    s.render.spp = 8
    return s


def test_the_passes_add_up_to_the_full_render():
    """A session's first pass is a quarter-resolution preview; its full-resolution passes (1, 1, 2,
    4 samples) merge into the image one render of 8 samples gives (the films add), drawn from the
    Sobol' sampler (the scene's default multi-jittered one stratifies only the whole count)."""
    s = _small_scene()
    session = viewport.ViewportSession(threads=2)
    try:
        session.set_scene(s, 8)
        session.set_view(32, 24, s.camera)
        f = session.wait(120)
        assert f is not None and f.done and f.samples == 8 and session.error is None
        whole = tracer.render(s, width=32, height=24, spp=8, sampler="sobol").image
        np.testing.assert_allclose(f.rgba[..., :3], whole, rtol=1e-5, atol=1e-6)
        what = [w for g, w, _ in session.timings if g == f.generation]
        assert what == ["preview", "1 spp", "2 spp", "4 spp", "8 spp"]
    finally:
        session.stop()
    assert viewport.pass_bounds(8) == [(0, 1), (1, 2), (2, 4), (4, 8)]
    assert viewport.pass_bounds(5) == [(0, 1), (1, 2), (2, 4), (4, 5)]


def test_a_new_view_restarts_the_rendering_and_an_unchanged_scene_does_not():
    """A view change while passes are under way cancels the pass in flight and starts again: the
    last image is the new camera's full render, and none of the old view's is published after the
    restart.  A scene handed in again that renders the same (a selection click re-exports it) is
    adopted: the passes go on, no restart."""
    import dataclasses
    s = _small_scene()
    session = viewport.ViewportSession(threads=2)
    try:
        session.set_scene(s, 256)
        session.set_view(48, 36, s.camera)
        _until(lambda: session.frame() is not None)
        assert session.restarts == 1
        session.set_scene(tracer.builtin("cornell"), 256)         # the same scene, exported again
        _until(lambda: session.adopted == 1)
        assert session.restarts == 1
        moved = dataclasses.replace(s.camera, position=tuple(np.array(s.camera.position) + (40.0, 0.0, 0.0)))
        assert session.set_view(48, 36, moved)
        assert not session.set_view(48, 36, moved)          # the same view: nothing to do
        session.set_scene(s, 8)                              # fewer samples (a restart too), to finish quickly
        f = session.wait(120)
        assert f.done and f.generation == session.generation and session.restarts in (2, 3)
        first = [t for t in session.timings if t[0] == 1]
        assert all(t[0] == 1 for t in session.timings[:len(first)])   # the first view's images, then none
        s2 = dataclasses.replace(s, camera=moved)
        np.testing.assert_allclose(f.rgba[..., :3], tracer.render(s2, width=48, height=36, spp=8, sampler="sobol").image,
                                   rtol=1e-5, atol=1e-6)
        # a material edit: compiled over the scene's geometry (no BVH built), restarted, the same image
        red = dataclasses.replace(s, materials=dict(s.materials, red=dataclasses.replace(s.materials["red"], color=(0.2, 0.2, 0.9))))
        before = session.material_only          # (the sample count's change took that path too)
        session.set_scene(red, 8)
        f = session.wait(120)
        assert session.material_only == before + 1 and f.done
        np.testing.assert_array_equal(f.rgba[..., :3], tracer.render(dataclasses.replace(red, camera=moved), width=48,
                                                                     height=36, spp=8, sampler="sobol").image)
    finally:
        session.stop()


def _export_on_update(exp, edit):
    from validation.bench_viewport import export_on_update
    scene, _, updates = export_on_update(edit, exp)
    assert scene is not None
    return scene, updates


def test_the_incremental_export_reexports_only_the_changed_geometry(factory):
    """ViewportExport keeps the exported meshes across updates: a material edit re-exports the
    material and keeps the cube's triangles (the same arrays), a vertex moved re-exports the cube."""
    exp = viewport.ViewportExport()
    s1, _ = exp.export(bpy.context.evaluated_depsgraph_get())
    cube = lambda s: [o for o in s.objects if o.name == "Cube"][0]
    bsdf = bpy.data.materials["Material"].node_tree.nodes["Principled BSDF"]

    def recolour():
        bsdf.inputs["Base Color"].default_value = (0.1, 0.7, 0.2, 1.0)
    s2, updates = _export_on_update(exp, recolour)
    assert ("Material", False) in updates
    assert cube(s2).shape.data is cube(s1).shape.data
    assert cube(s2).material.base_color[:3] == pytest.approx((0.1, 0.7, 0.2))

    def move_a_vertex():
        mesh = bpy.data.objects["Cube"].data
        mesh.vertices[0].co.x += 0.5
        mesh.update()
    s3, updates = _export_on_update(exp, move_a_vertex)
    assert ("Object", True) in updates
    assert cube(s3).shape.data is not cube(s1).shape.data
    assert np.asarray(cube(s3).shape.data.positions).max() == pytest.approx(1.5, rel=1e-6)
    # a plain full export agrees with the incremental one, and the cube's old mesh left the cache
    from addon.exporter import export_scene
    fresh, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    np.testing.assert_array_equal(np.asarray(cube(fresh).shape.data.positions), np.asarray(cube(s3).shape.data.positions))
    assert not any(v is cube(s1).shape.data for v in exp.ctx.meshes.values())


class _Engine:
    """What view_update and view_draw use of the RenderEngine (bpy makes engines itself)."""
    from addon.engine import TracerRenderEngine as _E
    view_update, view_draw, _can_denoise = _E.view_update, _E.view_draw, _E._can_denoise

    def __init__(self):
        self._viewport = self._viewport_export = self._viewport_failed = None
        self._viewport_warnings = []
        self.stats, self.redraws, self.reports = "", 0, []

    def report(self, kind, text):
        self.reports.append((kind, text))

    def update_stats(self, a, b):
        self.stats = b

    def tag_redraw(self):
        self.redraws += 1


def test_the_engines_view_update_and_view_draw_render_the_viewport(factory, monkeypatch):
    """view_update exports the scene into the session, view_draw gives it the viewport's view (from
    the region's matrices), draws the latest image (recorded here: headless bpy has no GPU) and
    asks for another draw while passes come; the header shows the samples done."""
    drawn = []
    monkeypatch.setattr(viewport, "draw", lambda engine, context, dg, frame: drawn.append(frame))
    factory.tracer.viewport_spp = 4
    eng = _Engine()
    dg = bpy.context.evaluated_depsgraph_get()
    eng.view_update(None, dg)
    assert eng._viewport is not None and eng._viewport_failed is None
    cam_obj = factory.camera
    V, P = _matrices(cam_obj, 40, 30)
    context = SimpleNamespace(region=SimpleNamespace(width=40, height=30),
                              region_data=SimpleNamespace(view_perspective="PERSP", view_matrix=V, window_matrix=P),
                              space_data=SimpleNamespace(clip_start=0.01, clip_end=100.0))
    try:
        end = time.monotonic() + 120
        while time.monotonic() < end:
            eng.view_draw(context, dg)
            if drawn and drawn[-1].done:
                break
            time.sleep(0.01)
        assert drawn and drawn[-1].done and drawn[-1].rgba.shape == (30, 40, 4), eng.stats
        assert eng.stats.startswith("Tracer | 4/4 samples") and eng.redraws > 0
        redraws = eng.redraws
        eng.view_draw(context, dg)
        assert eng.redraws == redraws               # converged: no more draws asked for
    finally:
        eng._viewport.stop()
