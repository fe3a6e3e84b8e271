"""The render engine: F12 and Render Animation through the tracer.

render() exports the evaluated depsgraph (exporter.py), then renders it where the add-on
preferences say (preferences.choose):
  - in Blender's Python: sample passes (tracer.render with sample ranges, merged exactly),
    the Render Result updated after each pass; the C core renders on its own threads and
    never touches bpy; test_break() is polled through the tracer's cancel callback (every
    10 ms), so Esc stops a pass within a fraction of a second;
  - through the tracer CLI, where the C core does not load in Blender's Python: the scene is
    saved to a temporary folder, `tracer render` runs as a subprocess, its progress bar
    drives Blender's, Esc sends it SIGINT, and the EXR (and AOVs) are read back;
  - on a Dask cluster (tracer.cluster): passes x tiles as tasks, the image updated as they
    arrive, Esc cancels the pending tasks.
Depth and normal AOVs arrive as the Depth and Normal passes when the view layer asks for them.

view_update and view_draw render the Rendered viewport through viewport.py's session (in Blender's
Python only: the viewport needs the C core in-process).
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import tempfile
import threading
import time
from types import SimpleNamespace

import numpy as np

import bpy

_PERCENT = re.compile(r"(\d+(?:\.\d+)?)%")
_CLIENTS: dict = {}


def _drain(stream, log: bytearray) -> None:
    for chunk in iter(lambda: stream.read1(4096), b""):
        log.extend(chunk)


def cluster_client(address: str):
    """One Dask client per address for the session (a LocalCluster starts once, not per frame)."""
    from tracer import cluster
    client = _CLIENTS.get(address)
    if client is None or client.status != "running":
        client = _CLIENTS[address] = cluster.client_for(address)
    return client


def close_clients() -> None:
    from tracer import cluster
    while _CLIENTS:
        cluster.close_client(_CLIENTS.popitem()[1])


def light_passes() -> tuple:
    """Cycles' light passes (View Layer > Passes > Light) as (our AOV, the view layer's switch, the
    pass name): tracer.result.LIGHT_PASSES, named as Blender 5.0 (and Cycles) register them, which
    the compositor's Render Layers sockets go by (diffuse_direct: use_pass_diffuse_direct, "Diffuse
    Direct")."""
    from tracer.result import LIGHT_PASSES
    return tuple((a, f"use_pass_{a}", a.replace("_", " ").title()) for a in LIGHT_PASSES)


def _store_denoising(layer) -> bool:
    """Whether the view layer asks for Cycles' Denoising Data passes."""
    return bool(getattr(getattr(layer, "cycles", None), "denoising_store_passes", False))


def border_window(render, width: int, height: int) -> tuple[int, int, int, int]:
    """The pixels (x0, y0, x1, y1), rows from the top, that Blender renders: the Render Region
    (border) when it is on, as Blender converts it (the fractions times the size, truncated),
    else the whole image."""
    if not getattr(render, "use_border", False):
        return 0, 0, width, height
    x0, x1 = int(render.border_min_x * width), int(render.border_max_x * width)
    b0, b1 = int(render.border_min_y * height), int(render.border_max_y * height)   # from the bottom
    x0, x1 = max(0, min(x0, width - 1)), max(1, min(x1, width))
    b0, b1 = max(0, min(b0, height - 1)), max(1, min(b1, height))
    if x1 <= x0 or b1 <= b0:
        return 0, 0, width, height
    return x0, height - b1, x1, height - b0


class TracerRenderEngine(bpy.types.RenderEngine):
    bl_idname = "TRACER"
    bl_label = "Tracer"
    bl_use_preview = False
    bl_use_postprocess = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._viewport = None           # the Rendered viewport's session (viewport.py), made by view_update
        self._viewport_export = None
        self._viewport_failed = None    # the last view_update's error, shown in the viewport's header
        self._viewport_warnings = []    # the last viewport export's warnings

    def __del__(self):
        session = getattr(self, "_viewport", None)
        if session is not None:
            session.stop()

    # ---- the Rendered viewport (viewport.py): like render(), nothing raised here may reach Blender
    def view_update(self, context, depsgraph):
        try:
            from .preferences import core_error
            from .viewport import ViewportExport, ViewportSession
            why = core_error()
            if why:     # the CLI and cluster backends serve F12; the viewport renders in this process
                raise RuntimeError(f"the Rendered viewport needs the tracer's C core in Blender's Python: {why}")
            settings = depsgraph.scene_eval.tracer
            if self._viewport is None:
                denoise = settings.use_viewport_denoising and self._can_denoise("inprocess")
                self._viewport = ViewportSession(denoise=denoise)
                self._viewport_export = ViewportExport()
            scene, ctx = self._viewport_export.export(depsgraph)
            self._viewport.set_scene(scene, settings.viewport_spp)
            self._viewport_warnings = list(ctx.warnings)
        except Exception as e:  # noqa: BLE001
            self._viewport_failed = f"Tracer: {type(e).__name__}: {e}"
            self.update_stats("", self._viewport_failed)
        else:
            self._viewport_failed = None

    def view_draw(self, context, depsgraph):
        try:
            from .viewport import draw, view_of_context
            session = self._viewport
            if session is None or self._viewport_failed:
                return
            session.set_view(*view_of_context(context, depsgraph))
            frame = session.frame()
            if frame is not None:
                draw(self, context, depsgraph, frame)
            if session.error:
                self.update_stats("", f"Tracer: {session.error}")
            elif frame is not None:
                spp = depsgraph.scene_eval.tracer.viewport_spp
                warned = self._viewport_warnings
                self.update_stats("", f"Tracer | {frame.samples}/{spp} samples" + (f" | {len(warned)} export warnings"
                                                                                   if warned else ""))
            if session.busy():
                self.tag_redraw()        # draw again: the worker publishes passes, it cannot ask Blender to draw
        except Exception as e:  # noqa: BLE001
            self.update_stats("", f"Tracer: {type(e).__name__}: {e}")

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", "COLOR")
        if renderlayer.use_pass_z:
            self.register_pass(scene, renderlayer, "Depth", 1, "Z", "VALUE")
        if renderlayer.use_pass_normal:
            self.register_pass(scene, renderlayer, "Normal", 3, "XYZ", "VECTOR")
        if renderlayer.use_pass_object_index:
            self.register_pass(scene, renderlayer, "Object Index", 1, "X", "VALUE")
        # Cycles' Emission and Environment passes: what the camera sees directly of emitters and of the world
        if renderlayer.use_pass_emit:
            self.register_pass(scene, renderlayer, "Emission", 3, "RGB", "COLOR")
        if renderlayer.use_pass_environment:
            self.register_pass(scene, renderlayer, "Environment", 3, "RGB", "COLOR")
        for _, switch, name in light_passes():
            if getattr(renderlayer, switch, False):
                self.register_pass(scene, renderlayer, name, 3, "RGB", "COLOR")
        if _store_denoising(renderlayer):
            # Cycles' Denoising Data passes (View Layer > Passes > Data > Denoising Data), what the
            # compositor's Denoise node takes beside the image: the first hit's normal and albedo
            self.register_pass(scene, renderlayer, "Denoising Normal", 3, "XYZ", "VECTOR")
            self.register_pass(scene, renderlayer, "Denoising Albedo", 3, "RGB", "COLOR")

    def render(self, depsgraph):
        # the boundary with Blender: nothing raised here may reach it (an exception out of a
        # RenderEngine callback can take Blender down, and the user's unsaved work with it);
        # every failure, the export's included, is a report in the info bar and the log
        try:
            self._render(depsgraph)
        except Exception as e:  # noqa: BLE001
            self.report({"ERROR"}, f"Tracer: {type(e).__name__}: {e}")

    def _render(self, depsgraph):
        from .exporter import export_scene
        from .preferences import BackendError, choose, preferences
        try:
            backend = choose(preferences())
        except BackendError as e:
            self.report({"ERROR"}, str(e))
            return
        scene, ctx = export_scene(depsgraph)
        for w in ctx.warnings:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, f"Tracer renders {backend.describe()}")
        layer = depsgraph.view_layer_eval
        aovs = (["depth"] if layer.use_pass_z else []) + (["normal"] if layer.use_pass_normal else [])
        aovs += (["emission"] if layer.use_pass_emit else []) + (["environment"] if layer.use_pass_environment else [])
        if layer.use_pass_object_index:
            # the Object Index pass: each object's Pass Index, looked up by the object AOV's index (-1: none: 0)
            aovs.append("object")
            self._pass_index = np.array([o.pass_index for o in scene.objects] + [0], np.float32)
        if _store_denoising(layer):
            aovs += [a for a in ("normal", "albedo") if a not in aovs]
        # a light pass asked for: its kind's colour too (Blender's light passes are divided by it)
        from tracer.result import LIGHT_PASSES, light_pass_color
        for aov, switch, _ in light_passes():
            if getattr(layer, switch, False):
                aovs += [a for a in (aov, light_pass_color(aov)) if a not in aovs]
        lighting = [a for a in aovs if a in ("emission", "environment") or a in LIGHT_PASSES]
        if lighting and scene.render.integrator != "path":
            self.report({"WARNING"}, f"Tracer: the light passes ({', '.join(lighting)}) are the path integrator's: "
                                     f"empty with {scene.render.integrator}")
        self._asked = list(aovs)
        self._denoise = scene.render.denoise and self._can_denoise(backend.kind)
        if self._denoise:
            from tracer.denoise import AOVS
            aovs += [a for a in AOVS if a not in aovs]
        if scene.render.film_transparent:
            aovs.append("alpha")     # the Combined pass's alpha
        rs = scene.render
        window = border_window(depsgraph.scene_eval.render, rs.width, rs.height)
        x0, y0, x1, y1 = window
        # the result covers the window, in the window's own coordinates (RenderEngine.size_x and
        # size_y are its size)
        result = self.begin_result(0, 0, x1 - x0, y1 - y0)
        if result is None:
            raise RuntimeError(f"Blender gave no render result for the {x1 - x0}x{y1 - y0} window "
                               f"{window} (engine size {self.size_x}x{self.size_y})")
        try:
            run = {"inprocess": self._render_inprocess, "cli": self._render_cli, "cluster": self._render_cluster}
            self._window = window
            run[backend.kind](scene, aovs, result, backend, depsgraph.scene_eval.tracer)
        except Exception as e:  # noqa: BLE001  (the boundary with Blender: show the error, do not crash)
            self.report({"ERROR"}, f"Tracer: {e}")
        finally:
            self.end_result(result)

    def _can_denoise(self, backend_kind: str) -> bool:
        """In Blender's Python the denoiser needs pyoidn there (the CLI's Python has it); a warning
        says when it is missing."""
        if backend_kind == "cli":
            return True
        try:
            import pyoidn  # noqa: F401
        except ImportError:
            self.report({"WARNING"}, "Tracer: Denoise needs pyoidn in Blender's Python (pip install pyoidn there, "
                                     "or render through the tracer CLI); the render is not denoised")
            return False
        return True

    def _final(self, r):
        """The finished render as it is shown: denoised when the scene asks (not a cancelled one)."""
        if getattr(self, "_denoise", False) and not getattr(r, "cancelled", False):
            from tracer.denoise import denoise
            return denoise(r)
        return r

    def _stats(self, scene, done: int, how: str) -> None:
        self.update_stats("", f"Tracer ({how}) | {scene.render.integrator} | {done}/{scene.render.spp} samples")

    def _render_inprocess(self, scene, aovs, result, backend, settings) -> None:
        import tracer
        rs = scene.render
        w, h, spp = rs.width, rs.height, rs.spp
        compiled = tracer.compile_scene(scene)
        n_passes = max(1, min(settings.passes, spp))
        bounds = np.unique(np.linspace(0, spp, n_passes + 1).astype(int))
        merged = None
        for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
            base = k / (len(bounds) - 1)
            x0, y0, x1, y1 = self._window
            region = None if (x0, y0, x1, y1) == (0, 0, w, h) else self._window
            part = tracer.render(compiled, sample_range=(int(a), int(b)), aovs=aovs, region=region,
                                 progress=lambda f: self.update_progress(base + f / (len(bounds) - 1)),
                                 cancel=self.test_break)
            if part.cancelled:
                break
            merged = part if merged is None else tracer.merge(merged, part)
            last = k == len(bounds) - 2
            self._write(result, self._final(merged) if last else merged, w, h)
            self.update_result(result)
            self._stats(scene, merged.samples, "in Blender" + (", denoised" if last and self._denoise else ""))

    def _render_cluster(self, scene, aovs, result, backend, settings) -> None:
        from tracer import cluster
        rs = scene.render
        last = [0.0]

        def progress(fraction, merged):
            self.update_progress(fraction)
            now = time.monotonic()
            if fraction >= 1.0 or now - last[0] > 0.25:      # tiles appear as they arrive
                last[0] = now
                self._write(result, merged, rs.width, rs.height)
                self.update_result(result)
                self._stats(scene, merged.samples, f"cluster {backend.address}")
        r = cluster.render(scene, cluster_client(backend.address), passes=backend.passes, tiles=backend.tiles,
                           aovs=aovs, progress=progress, cancel=self.test_break)
        if not r.cancelled:
            self._write(result, self._final(r), rs.width, rs.height)

    def _render_cli(self, scene, aovs, result, backend, settings) -> None:
        """Export to a temporary folder, run `tracer render` there, read the image back; the
        progress bar follows the CLI's, Esc interrupts it (SIGINT: it writes nothing)."""
        import tracer
        rs = scene.render
        with tempfile.TemporaryDirectory(prefix="tracer-render-") as tmp:
            path = os.path.join(tmp, "scene.json")
            tracer.save_scene(scene, path)
            out = os.path.join(tmp, "render.exr")
            # the CLI denoises as the scene says, and reads the albedo and normal itself
            shown = [a for a in aovs if not (self._denoise and a in ("albedo", "normal") and a not in self._asked)]
            argv = backend.command + ["render", path, "-o", out] + (["--aov", ",".join(shown)] if shown else [])
            proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp)
            log = bytearray()
            reader = threading.Thread(target=lambda: _drain(proc.stderr, log), daemon=True)
            reader.start()
            self._stats(scene, 0, "tracer CLI")
            while proc.poll() is None:
                if self.test_break():
                    proc.send_signal(signal.SIGINT)
                    try:
                        proc.wait(timeout=2)
                    except subprocess.TimeoutExpired:
                        proc.kill()
                        proc.wait()
                    return
                found = _PERCENT.findall(log[-200:].decode("utf-8", "replace"))
                if found:
                    self.update_progress(float(found[-1]) / 100)
                time.sleep(0.05)
            proc.stdout.read()
            reader.join(timeout=5)
            if proc.returncode != 0:
                text = log.decode("utf-8", "replace").replace("\r", "\n").strip().splitlines()
                raise RuntimeError(f"`{' '.join(argv[:len(backend.command) + 1])}` failed (exit {proc.returncode}): "
                                   + (text[-1] if text else "no message"))
            try:
                image = tracer.read_image(out, "linear")
            except ImportError:      # no OpenImageIO in this Python: Blender reads the EXR itself
                result.layers[0].load_from_file(out)
                if aovs:
                    self.report({"WARNING"}, "Tracer: the Depth and Normal passes need OpenImageIO in Blender's Python "
                                             "when rendering through the CLI")
                return
            stem = os.path.splitext(out)[0]
            got = {a: tracer.read_image(f"{stem}.{a}.exr", "linear", allow_nonfinite=True) for a in shown}
            for k in ("depth", "alpha"):
                if k in got and got[k].ndim == 3:
                    got[k] = got[k][..., 0]
            self._write(result, SimpleNamespace(image=image, aovs=got), rs.width, rs.height)
            self._stats(scene, rs.spp, "tracer CLI")

    def _write(self, result, r, w, h) -> None:
        """Write a render (of the whole w x h image, or of the border window alone) into the
        result, which Blender sized to the window."""
        x0, y0, x1, y1 = getattr(self, "_window", (0, 0, w, h))
        image, aovs = r.image, dict(r.aovs)
        if image.shape[:2] == (h, w) and (x1 - x0, y1 - y0) != (w, h):   # crop the full render
            image = image[y0:y1, x0:x1]
            aovs = {k: v[y0:y1, x0:x1] for k, v in aovs.items()}
        w, h = x1 - x0, y1 - y0
        r = SimpleNamespace(image=image, aovs=aovs)
        layer = result.layers[0]
        rgba = np.ones((h, w, 4), np.float32)
        rgba[..., :3] = r.image
        if "alpha" in r.aovs:
            rgba[..., 3] = r.aovs["alpha"]
        # Blender's rows run bottom-up
        layer.passes["Combined"].rect.foreach_set(np.ascontiguousarray(rgba[::-1]).ravel())
        if "depth" in r.aovs and "Depth" in layer.passes:
            d = np.where(np.isfinite(r.aovs["depth"]), r.aovs["depth"], 1e10).astype(np.float32)
            layer.passes["Depth"].rect.foreach_set(np.ascontiguousarray(d[::-1]).ravel())
        if "normal" in r.aovs and "Normal" in layer.passes:
            layer.passes["Normal"].rect.foreach_set(np.ascontiguousarray(r.aovs["normal"][::-1]).ravel())
        if "object" in r.aovs and "Object Index" in layer.passes:
            ids = np.asarray(r.aovs["object"]).astype(np.int64)
            if ids.ndim == 3:
                ids = ids[..., 0]
            index = self._pass_index[np.where(ids >= 0, ids, len(self._pass_index) - 1)]
            layer.passes["Object Index"].rect.foreach_set(np.ascontiguousarray(index[::-1], np.float32).ravel())
        for aov, name in (("normal", "Denoising Normal"), ("albedo", "Denoising Albedo"), ("emission", "Emission"),
                          ("environment", "Environment")):
            if aov in r.aovs and name in layer.passes:
                layer.passes[name].rect.foreach_set(np.ascontiguousarray(r.aovs[aov][::-1], np.float32).ravel())
        from tracer.result import divided_light_pass
        for aov, _, name in light_passes():
            if aov in r.aovs and name in layer.passes:
                v = r.aovs[aov] if aov.endswith("_color") else divided_light_pass(r.aovs, aov)
                layer.passes[name].rect.foreach_set(np.ascontiguousarray(v[::-1], np.float32).ravel())
