"""Rendered viewport shading: the scene rendered progressively into a 3D viewport.

The engine's view_update and view_draw (engine.py) drive one ViewportSession per viewport:

- view_update (the depsgraph changed: an edit, a frame change, entering Rendered mode) exports the
  scene again through the exporter, with a cache kept across updates (ViewportExport): meshes are
  exported once and again only when the depsgraph reports their geometry changed, so a material or
  light edit re-exports materials, lights and transforms, not the triangles;
- view_draw reads the viewport's own camera (its view and projection matrices: camera_from_view)
  and size; a change restarts the rendering with the new camera, no export;
- a worker thread renders: the scene compiled (the C core builds its BVHs without the GIL, so
  Blender's UI keeps running; after an edit of materials alone, tracer.render.compile_materials
  puts the new materials over the compiled geometry and builds no BVH), a first pass at a quarter of the resolution, then full-resolution
  passes of 1, 1, 2, 4, ... samples, consecutive sample ranges of the viewport's sample count
  merged exactly (tracer.merge), each published for the next draw, drawn from the Sobol' sampler
  whose every power-of-two prefix is stratified (viewport_sampler).  A restart sets the pass in
  flight's cancel event: the C core stops within a pixel.  Nothing here touches bpy off the main
  thread.

Denoising (the viewport's Denoise option): the latest image is denoised by Open Image Denoise,
guided by the first hit's albedo and normal, when pyoidn is installed in Blender's Python.
"""
from __future__ import annotations

import dataclasses
import math
import threading
import time
from typing import Optional

import numpy as np

from tracer.scene import types as T

PREVIEW_DIVIDER = 4      # the first pass's resolution: the viewport's divided by this


# ---------------------------------------------------------------- the viewport's camera

def camera_from_view(view_matrix, window_matrix, clip_start: float = 0.0, clip_end: float = 0.0,
                     ortho_back: float = 0.0):
    """The scene format's camera that shows what Blender's view shows: view_matrix maps world to
    view space (the camera looks down -Z, +Y up), window_matrix is the OpenGL projection Blender
    draws the viewport with (rv3d.window_matrix; Object.calc_matrix_camera for a camera), for
    square pixels (the image's aspect ratio is the projection's).  Perspective: tan(fov_x / 2) = 1 / P[0][0], the frustum's off-centre
    P[0][2], P[1][2] as the lens shift (ours is a fraction of the width, as Blender's of the
    fitted dimension); orthographic (P[3][3] = 1): half width 1 / P[0][0], the off-centre
    -P[0][3], -P[1][3].  ortho_back: an orthographic view's eye moved back along the view by this
    much, since Blender's orthographic viewport sees what lies behind its view point too."""
    V = np.asarray(view_matrix, np.float64).reshape(4, 4)
    P = np.asarray(window_matrix, np.float64).reshape(4, 4)
    if not (np.isfinite(V).all() and np.isfinite(P).all()) or P[0, 0] == 0 or P[1, 1] == 0:
        raise ValueError("the viewport's view or projection matrix is degenerate")
    C = np.linalg.inv(V)                       # view to world
    pos, up, back = C[:3, 3], C[:3, 1], C[:3, 2]
    forward = -back / np.linalg.norm(back)
    up = up / np.linalg.norm(up)
    if abs(P[3, 3] - 1.0) < 1e-9 and P[3, 2] == 0.0:          # orthographic
        # the view's centre at x = -P03 / P00, y = -P13 / P11; ours shifts by fractions of the full
        # width 2 / P00
        shift = (-P[0, 3] / 2.0, -P[1, 3] / P[1, 1] * P[0, 0] / 2.0)
        eye = pos - forward * ortho_back
        return T.OrthographicCamera(position=tuple(eye), look_at=tuple(eye + forward), up=tuple(up),
                                    size=float(1.0 / P[0, 0]), fov_axis="x", shift=(float(shift[0]), float(shift[1])),
                                    near_clip=0.0, far_clip=float(clip_end + ortho_back) if clip_end else 0.0)
    fov = math.degrees(2.0 * math.atan(1.0 / P[0, 0]))
    # the frustum's centre at unit distance: x = P02 / P00, y = P12 / P11; ours shifts by fractions of
    # the full width (2 / P00)
    shift = (P[0, 2] / 2.0, P[1, 2] / P[1, 1] * P[0, 0] / 2.0)
    return T.PerspectiveCamera(position=tuple(pos), look_at=tuple(pos + forward), up=tuple(up), fov=min(fov, 179.0),
                               fov_axis="x", shift=(float(shift[0]), float(shift[1])),
                               near_clip=float(max(clip_start, 0.0)), far_clip=float(max(clip_end, 0.0)))


def view_of_context(context, depsgraph):
    """(width, height, camera) of the 3D viewport being drawn: its region's size, its view and
    projection matrices (in camera view, the scene camera's depth of field too)."""
    region, rv3d, v3d = context.region, context.region_data, context.space_data
    w, h = int(region.width), int(region.height)
    if rv3d.view_perspective == "CAMERA" and depsgraph.scene_eval.camera is not None:
        cam_obj = depsgraph.scene_eval.camera
        cam = cam_obj.data
        camera = camera_from_view(rv3d.view_matrix, rv3d.window_matrix, cam.clip_start, cam.clip_end)
        if cam.type == "PERSP" and cam.dof.use_dof:
            from .exporter import ExportContext, export_camera
            exported = export_camera(ExportContext(), cam_obj, w, h)
            camera = dataclasses.replace(camera, aperture_radius=exported.aperture_radius,
                                         focus_distance=exported.focus_distance)
        return w, h, camera
    ortho = rv3d.view_perspective == "ORTHO"
    camera = camera_from_view(rv3d.view_matrix, rv3d.window_matrix, 0.0 if ortho else v3d.clip_start, v3d.clip_end,
                              ortho_back=v3d.clip_end / 2 if ortho else 0.0)
    return w, h, camera


# ---------------------------------------------------------------- incremental export

class ViewportExport:
    """The exporter with caches kept across the viewport's updates: each update forgets only what
    the depsgraph says changed (an object's geometry; materials, images and the world are
    re-exported on any update, cheaply)."""

    def __init__(self):
        from .exporter import ExportContext
        self.ctx = ExportContext()
        self.exports = 0

    def forget(self, depsgraph) -> int:
        """Drop the cached meshes of the objects whose geometry this update changed (and the image
        pixels when an image changed); returns how many meshes went.  An update names the original
        datablocks; the cache is keyed by the evaluated meshes, looked up by the objects' names."""
        import bpy
        from .exporter import forget_meshes
        names, pointers = set(), set()
        for u in depsgraph.updates:
            idb = u.id
            if isinstance(idb, bpy.types.Image):
                self.ctx.images.clear()
            if not u.is_updated_geometry:
                continue
            names.add(idb.name_full)
            pointers.add(idb.as_pointer())
            for ob in (getattr(idb, "original", None), idb, depsgraph.objects.get(idb.name_full)):
                data = getattr(ob, "data", None)
                if data is not None:
                    pointers.add(data.as_pointer())
            if isinstance(idb, bpy.types.Mesh):      # the objects that show the mesh
                for ob in depsgraph.objects:
                    if ob.type == "MESH" and ob.original.data is not None and ob.original.data.name_full == idb.name_full:
                        names.add(ob.name_full)
                        pointers.add(ob.data.as_pointer())
        return forget_meshes(self.ctx, names, pointers)

    def export(self, depsgraph):
        """The scene and the export's context (its warnings are this export's); the meshes this
        export did not use leave the cache after it (a deleted object's, an edited mesh's old one)."""
        from .exporter import export_scene, forget_meshes
        if self.exports:
            self.forget(depsgraph)
        self.ctx.materials.clear()
        self.ctx.warnings.clear()
        self.ctx.used = set()
        self.exports += 1
        out = export_scene(depsgraph, self.ctx)
        forget_meshes(self.ctx, keep=self.ctx.used)
        return out


# ---------------------------------------------------------------- progressive rendering

@dataclasses.dataclass
class Frame:
    """One published image: RGBA float32, rows from the top, at its own resolution (the first
    pass is smaller than the viewport), after `samples` samples of the scene `generation`."""
    rgba: np.ndarray
    samples: int
    generation: int
    done: bool


DONE = ("done",)   # the progress of a session whose passes are all rendered


def pass_bounds(spp: int) -> list[tuple[int, int]]:
    """The full-resolution passes' sample ranges: 1, 1, 2, 4, ... samples, doubling, up to spp."""
    out, a, n = [], 0, 1
    while a < spp:
        b = min(spp, a + n)
        out.append((a, b))
        n = max(1, b)
        a = b
    return out


class ViewportSession:
    """Renders one viewport's scene progressively on a worker thread (module text).

    The main thread hands in scenes (set_scene, after each export) and views (set_view, at each
    draw); either sets the cancel event of the pass in flight.  The worker then decides: a view
    that differs, or a scene that renders differently (its packed arrays' hash, its render
    settings, the sample count), restarts the passes (a new generation); a scene that renders the
    same (an update that changed nothing the tracer sees: a selection, a viewport-only setting)
    is adopted and the passes go on from the last one finished, losing only the cancelled one."""

    def __init__(self, threads: Optional[int] = None, denoise: bool = False):
        self.threads = threads
        self.denoise = denoise
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._pending_scene = None   # (scene, spp) handed in, not yet looked at by the worker
        self._view = None            # (width, height, camera): the latest the main thread gave
        self._cancel = threading.Event()
        self._frame: Optional[Frame] = None
        self._error: Optional[str] = None
        self._stop = False
        self._generation = 0         # the worker's: bumped at each restart
        self._working = False        # the worker has passes to render (or a hand-in to look at)
        self.restarts = 0
        self.adopted = 0             # scenes taken in without a restart
        self.material_only = 0       # scenes compiled over the last one's geometry (tracer.render.compile_materials)
        self.timings: list[tuple[int, str, float]] = []   # (generation, what, seconds since its hand-in)
        self._handed = time.perf_counter()
        self._thread = threading.Thread(target=self._run, name="tracer-viewport", daemon=True)
        self._thread.start()

    # -- the main thread's side
    def set_scene(self, scene: T.Scene, spp: int) -> None:
        """A new export: the worker compiles it, or keeps rendering if it renders the same."""
        with self._lock:
            self._pending_scene = (scene, max(1, int(spp)))
            self._hand_in()

    def set_view(self, width: int, height: int, camera) -> bool:
        """The viewport's size and camera; a change restarts the rendering (True)."""
        view = (int(width), int(height), camera)
        with self._lock:
            if self._view is not None and self._view[:2] == view[:2] and self._view[2] == camera:
                return False
            self._view = view
            self._hand_in()
            return True

    def frame(self) -> Optional[Frame]:
        """The latest published image (after a restart, the previous view's until the new one's
        first pass is done)."""
        with self._lock:
            return self._frame

    @property
    def error(self) -> Optional[str]:
        with self._lock:
            return self._error

    @property
    def generation(self) -> int:
        with self._lock:
            return self._generation

    def busy(self) -> bool:
        """Whether more passes (or a restart) are coming."""
        with self._lock:
            return self._error is None and self._working

    def wait(self, timeout: float = 60.0) -> Optional[Frame]:
        """Block until the worker has nothing left to do (tests, benches): the last frame."""
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.busy():
            time.sleep(0.002)
        return self.frame()

    def stop(self) -> None:
        with self._lock:
            self._stop = True
            self._cancel.set()
            self._wake.notify_all()
        self._thread.join(timeout=5)

    def _hand_in(self) -> None:  # (with the lock held)
        self._working = True
        self._error = None
        self._handed = time.perf_counter()
        self._cancel.set()
        self._wake.notify_all()

    # -- the worker's side
    def _publish(self, gen: int, rgba: np.ndarray, samples: int, done: bool, what: str) -> None:
        with self._lock:
            self._frame = Frame(rgba, samples, gen, done)
            self.timings.append((gen, what, time.perf_counter() - self._handed))

    def _run(self) -> None:
        import tracer
        current = None       # (scene, compiled, spp, hash)
        view = None
        progress = None      # (merged result or None, index of the next full-resolution pass); None: preview
                             # next; DONE
        gen = 0
        while True:
            with self._lock:
                while not self._stop and not self._working:
                    self._wake.wait()
                if self._stop:
                    return
                pending, self._pending_scene = self._pending_scene, None
                new_view = self._view
                self._cancel = threading.Event()
                cancel = self._cancel
            restart = False
            try:
                if pending is not None:
                    scene, spp = pending
                    if current is None:       # nothing to compare with: compile, then its digest (one packing)
                        compiled = tracer.compile_scene(scene)
                        current = (scene, compiled, spp, scene_digest(scene, compiled.hash))
                        restart = True
                    digest = current[3] if restart else scene_digest(scene)
                    if (digest, spp) != (current[3], current[2]):
                        # it renders differently: over the compiled geometry when only materials,
                        # textures or settings changed (no BVH built), else a full compile
                        compiled = tracer.compile_materials(current[1], scene)
                        with self._lock:
                            self.material_only += compiled is not None
                        current = (scene, compiled or tracer.compile_scene(scene), spp, digest)
                        restart = True
                    elif not restart:
                        with self._lock:
                            self.adopted += 1
                if new_view != view:
                    view, restart = new_view, True
                if current is None or view is None:
                    with self._lock:
                        if self._pending_scene is None and self._view == view:
                            self._working = False
                    continue
                if restart:
                    with self._lock:
                        self._generation += 1
                        gen = self._generation
                        self.restarts += 1
                    progress = None
                progress = self._step(tracer, gen, current, view, progress, cancel)
                if progress is DONE:
                    with self._lock:
                        if self._pending_scene is None and self._view == view and not cancel.is_set():
                            self._working = False
            except Exception as e:  # noqa: BLE001  (shown in the viewport's header, never raised into Blender)
                with self._lock:
                    self._error = f"{type(e).__name__}: {e}"
                    self._working = False

    def _step(self, tracer, gen, current, view, progress, cancel):
        """Render the next pass; returns the progress after it (DONE after the last one; the same
        progress when the pass was cancelled)."""
        if progress is DONE:
            return DONE
        scene, compiled, spp, _ = current
        width, height, camera = view
        shown = dataclasses.replace(compiled, scene=dataclasses.replace(compiled.scene, camera=camera))
        aovs = ("alpha",) if compiled.scene.render.film_transparent else ()
        if self.denoise:
            aovs += ("albedo", "normal")
        common = dict(threads=self.threads, cancel_event=cancel, region=None, spp=spp, aovs=aovs,
                      sampler=viewport_sampler(compiled.scene))
        if progress is None:      # the first pass, small: something to look at at once
            pw, ph = max(1, width // PREVIEW_DIVIDER), max(1, height // PREVIEW_DIVIDER)
            if (pw, ph) != (width, height):
                r = tracer.render(shown, width=pw, height=ph, sample_range=(0, 1), **common)
                if r.cancelled:
                    return None
                self._publish(gen, _rgba(r), 0, False, "preview")
            return (None, 0)
        merged, k = progress
        bounds = pass_bounds(spp)
        a, b = bounds[k]
        r = tracer.render(shown, width=width, height=height, sample_range=(a, b), **common)
        if r.cancelled:
            return progress
        merged = r if merged is None else tracer.merge(merged, r)
        last = k == len(bounds) - 1
        out = merged
        if self.denoise and merged.samples >= 4:
            from tracer.denoise import denoise
            out = denoise(merged)
        self._publish(gen, _rgba(out), merged.samples, last, f"{merged.samples} spp")
        return DONE if last else (merged, k + 1)


def viewport_sampler(scene: T.Scene) -> str:
    """The sampler of the viewport's passes: Owen-scrambled Sobol' (every prefix of 2^k samples
    stratified, so each pass's image is) where the scene has the default multi-jittered pattern
    (stratified only once all of its samples are in: the best for F12's final image, not for the
    passes on the way; validation/bench_viewport.py measures both); the scene's own otherwise."""
    return "sobol" if scene.render.sampler == "stratified" else scene.render.sampler


def scene_digest(scene: T.Scene, packed_hash: Optional[str] = None) -> str:
    """What the viewport's renders depend on, but its camera and size and sample count (its own):
    the packed arrays' hash (meshes, materials, lights, world; a compiled scene's `hash` when
    given) and the other render settings."""
    import hashlib
    from tracer.render import scene_hash
    from tracer.scene.pack import pack_scene
    settings = dataclasses.replace(scene.render, width=1, height=1, spp=1, region=None)
    packed_hash = packed_hash or scene_hash(pack_scene(scene))
    return hashlib.sha256((packed_hash + repr(settings)).encode()).hexdigest()


def _rgba(r) -> np.ndarray:
    h, w = r.image.shape[:2]
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = r.image
    if "alpha" in r.aovs:
        rgba[..., 3] = r.aovs["alpha"]
    return rgba


# ---------------------------------------------------------------- drawing (Blender's main thread)

def draw(engine, context, depsgraph, frame: Frame) -> None:
    """The frame as a texture over the whole region, through Blender's display transform (the
    scene's view transform and look, as Cycles' viewport shows them)."""
    import gpu
    from gpu_extras.presets import draw_texture_2d
    h, w = frame.rgba.shape[:2]
    pixels = np.ascontiguousarray(frame.rgba[::-1]).ravel()          # OpenGL's rows run bottom-up
    buf = gpu.types.Buffer("FLOAT", len(pixels), pixels)
    texture = gpu.types.GPUTexture((w, h), format="RGBA16F", data=buf)
    gpu.state.blend_set("ALPHA_PREMULT")
    engine.bind_display_space_shader(depsgraph.scene_eval)
    draw_texture_2d(texture, (0, 0), context.region.width, context.region.height)
    engine.unbind_display_space_shader()
    gpu.state.blend_set("NONE")
