"""The `tracer` command line.

    tracer render SCENE [-o OUT] [--spp N] [--size WxH] [--integrator raycast|whitted|path]
                        [--max-depth D] [--min-contribution C] [--threads T] [--seed S]
                        [--rr-depth R] [--sampler stratified|independent]
                        [--aov depth,normal,albedo,object,alpha,emission,environment] [--card-ppm FILE] [--quiet]
                        [--cluster ADDRESS [--passes K] [--tiles N]] [--frames A..B]
    tracer scenes
    tracer info SCENE

SCENE is a scene file (.json) or the name of a built-in scene.  Exit status: 0 on
success, 2 on bad input (with a message naming the file and the field), 130 when
interrupted with Ctrl-C (nothing is written then).
"""
from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
import time
from typing import Optional, Sequence

import numpy as np

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        w, h = int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH (e.g. 512x512), got {text!r}") from None
    if w < 1 or h < 1 or w > 65536 or h > 65536:
        raise argparse.ArgumentTypeError(f"size must be between 1x1 and 65536x65536, got {text!r}")
    return w, h


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tracer", description="Ray casting and Whitted ray tracing with a C core.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render a scene file or a built-in scene")
    r.add_argument("scene", help="scene file (.json) or built-in scene name (see `tracer scenes`)")
    r.add_argument("-o", "--output", help="output image (.exr linear float, .png sRGB); "
                   "default renders/NAME.exr and renders/NAME.png")
    r.add_argument("--spp", type=int, help="samples per pixel")
    r.add_argument("--size", type=_size, help="image size WxH")
    r.add_argument("--integrator", choices=["raycast", "whitted", "path"], help="rendering algorithm "
                   "(path: physically based, needs physically based materials)")
    r.add_argument("--max-depth", type=int, help="maximum recursive bounces")
    r.add_argument("--min-contribution", type=float, help="stop a ray branch once its weight is at most this")
    r.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    r.add_argument("--seed", type=int, help="random seed")
    r.add_argument("--rr-depth", type=int, help="path: Russian roulette from this depth on")
    r.add_argument("--sampler", choices=["sobol", "stratified", "independent"], help="sample pattern")
    r.add_argument("--aov", default="", help="comma-separated AOVs to write beside the image: "
                   "depth,normal,albedo,object,alpha,emission (the emission the camera sees directly),environment (the "
                   "background it sees), and the path integrator's light passes diffuse_direct, diffuse_indirect, "
                   "diffuse_color, glossy_*, transmission_* (tracer.render.LIGHT_PASSES)")
    r.add_argument("--denoise", action=argparse.BooleanOptionalAction, default=None,
                   help="denoise the image with Intel Open Image Denoise, guided by the albedo and normal "
                   "(default: the scene's render.denoise)")
    r.add_argument("--card-ppm", metavar="FILE",
                   help="also write the business card program's own 8-bit mapping: "
                   "byte = int(9 + 3.5 * spp * mean) mod 256, as a binary PPM")
    r.add_argument("--cluster", metavar="ADDRESS", help="render on a Dask cluster: a scheduler address "
                   "(tcp://host:8786) or local:N for a local cluster of N worker processes")
    r.add_argument("--passes", type=int, default=8, help="with --cluster: sample passes (tasks) to split into")
    r.add_argument("--tiles", type=int, default=1, help="with --cluster: image tiles (tasks) per pass")
    r.add_argument("--frames", type=_frames, metavar="A..B", help="render frames A to B: SCENE and -o have '#' "
                   "where the frame number goes (shot_####.json, as the Blender exporter writes them)")
    r.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME=VALUE",
                   help="Mitsuba XML scenes: override a <default name=...> (repeatable)")
    r.add_argument("--adaptive", type=float, metavar="THRESHOLD",
                   help="adaptive sampling: stop a pixel once its estimated relative error is at most THRESHOLD "
                        "(e.g. 0.01); --spp is then the most a pixel gets (tracer/adaptive.py)")
    r.add_argument("--budget", type=float, metavar="MEAN_SPP",
                   help="adaptive: spend a mean of MEAN_SPP samples a pixel where they lower the image's relMSE most "
                        "(each pixel's share grows with the square root of its relative variance); --spp caps a pixel")
    r.add_argument("--min-spp", type=int, default=16, help="adaptive: the first pass's samples (default 16)")
    r.add_argument("--time-limit", type=float, metavar="SECONDS",
                   help="adaptive: start no pass that would end after SECONDS")
    r.add_argument("--target-error", type=float, metavar="RELMSE",
                   help="adaptive: stop once the image's estimated relMSE is at most RELMSE")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    sub.add_parser("scenes", help="list the built-in scenes")
    i = sub.add_parser("info", help="what a scene holds and which features a render uses")
    i.add_argument("scene")
    return p


def _load(name: str, defines: Sequence[str] = ()):
    import tracer
    from tracer.scene import SceneError
    d = {}
    for item in defines:
        if "=" not in item:
            raise ValueError(f"-D {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        d[k.strip()] = v
    if os.path.exists(name) or name.endswith((".json", ".xml")) or os.sep in name:
        return tracer.load_scene(name, d)
    if d:
        raise ValueError("-D applies to Mitsuba XML scenes only")
    try:
        return tracer.builtin(name)
    except KeyError as e:
        raise SceneError(name, "", e.args[0] + "; or give a path to a .json scene file") from None


class _Progress:
    """tqdm's bar on stderr for a render's fraction done: the share done, the samples (or frames) done of
    all, the time spent and left, and the rate (samples/s)."""

    def __init__(self, enabled: bool, label: str, total: int, unit: str):
        from tqdm import tqdm
        self.total = max(int(total), 1)
        self.bar = tqdm(total=self.total, desc=label, unit=unit, unit_scale=True, file=sys.stderr,
                        disable=not enabled or sys.stderr is None, mininterval=0.1, dynamic_ncols=True,
                        bar_format="{desc} {percentage:5.1f}%|{bar}| {n_fmt}/{total_fmt} {unit} "
                                   "[{elapsed}<{remaining}, {rate_fmt}]")

    def __call__(self, fraction: float) -> None:
        n = min(self.total, max(0, round(fraction * self.total)))
        if n > self.bar.n:
            self.bar.update(n - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def card_ppm_bytes(image: np.ndarray, spp: int) -> bytes:
    """The business card program's output mapping: it prints (int)(9 + 3.5 * sum of S())
    through %c, i.e. the low byte of the truncated value."""
    h, w = image.shape[:2]
    vals = np.trunc(9.0 + 3.5 * spp * image.astype(np.float64)).astype(np.int64) & 0xFF
    return f"P6 {w} {h} 255 ".encode("ascii") + vals.astype(np.uint8).tobytes()


def _frames(text: str) -> list[int]:
    try:
        a, b = text.split("..") if ".." in text else (text, text)
        a, b = int(a), int(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A..B (e.g. 1..250) or one frame number, got {text!r}") from None
    if b < a or b - a >= 1_000_000:
        raise argparse.ArgumentTypeError(f"frame range {text!r} must have A <= B and fewer than 10^6 frames")
    return list(range(a, b + 1))


def frame_path(pattern: str, frame: int) -> str:
    """Blender's convention: the last run of '#' in the file name is the zero-padded frame
    number (at least that many digits)."""
    import re
    head, tail = os.path.split(pattern)
    runs = list(re.finditer(r"#+", tail))
    if not runs:
        raise ValueError(f"{pattern}: with --frames the path needs '#' characters where the frame number goes "
                         "(e.g. shot_####.json)")
    m = runs[-1]
    return os.path.join(head, tail[:m.start()] + f"{frame:0{len(m.group())}d}" + tail[m.end():])


def _adaptive(args: argparse.Namespace) -> bool:
    """Whether the render is adaptive (any of its options given)."""
    return any(v is not None for v in (args.adaptive, args.time_limit, args.target_error, args.budget))


def _render_kwargs(args: argparse.Namespace) -> tuple[dict, list[str]]:
    import tracer
    kw = {}
    if args.size:
        kw["width"], kw["height"] = args.size
    for k in ("spp", "integrator", "max_depth", "min_contribution", "threads", "seed", "rr_depth", "sampler"):
        v = getattr(args, k)
        if v is not None:
            kw[k] = v
    aovs = [a for a in args.aov.split(",") if a]
    for a in aovs:
        if a not in tracer.AOVS:
            raise ValueError(f"--aov: unknown AOV {a!r} (known: {', '.join(tracer.AOVS)})")
    if args.output:
        ext = os.path.splitext(args.output)[1].lower()
        if ext not in (".exr", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".hdr"):
            raise ValueError(f"-o: unsupported output extension {ext!r} (use .exr or .png)")
    if args.tiles < 1 or args.passes < 1:
        raise ValueError("--tiles and --passes must be >= 1")
    if (args.tiles > 1) and not args.cluster:
        raise ValueError("--tiles splits a render into cluster tasks; it needs --cluster")
    if _adaptive(args) and (args.cluster or args.frames):
        raise ValueError("--adaptive, --budget, --time-limit and --target-error render on this machine, one frame")
    return kw, aovs


def _denoised(args, scene) -> bool:
    return scene.render.denoise if args.denoise is None else bool(args.denoise)


def _with_denoise_aovs(aovs: list[str], denoise: bool) -> list[str]:
    """The AOVs to render: the requested ones, and the albedo and normal the denoiser reads."""
    from tracer.denoise import AOVS
    return aovs + [a for a in AOVS if a not in aovs] if denoise else aovs


def _finish(result, aovs: list[str], denoise: bool):
    """The result to write: denoised when asked, with only the requested AOVs."""
    if denoise:
        from tracer.denoise import denoise as run
        result = run(result)
    if set(result.aovs) - set(aovs):
        from dataclasses import replace
        result = replace(result, aovs={k: v for k, v in result.aovs.items() if k in aovs})
    return result


def _write_outputs(result, outputs: list[str], card_ppm: Optional[str] = None, color_management=None) -> list[str]:
    """The image to each output (PNG and JPEG encoded by the scene's color_management), its AOVs
    beside the first as EXR."""
    import tracer
    from tracer.atomic import atomic_write_bytes
    meta = result.metadata()
    for out in outputs:
        tracer.write_image(out, result.image, meta, color_management)
    stem = os.path.splitext(outputs[0])[0]
    for name, buf in result.aovs.items():
        tracer.write_exr(f"{stem}.{name}.exr", buf, meta)
    if card_ppm:
        atomic_write_bytes(card_ppm, card_ppm_bytes(result.image, result.samples))
        outputs = outputs + [card_ppm]
    return outputs


@contextlib.contextmanager
def _sigint_sets(event: threading.Event):
    """Ctrl-C sets `event` (the render stops at its workers' next row and returns) instead of
    raising KeyboardInterrupt wherever the main thread happens to be: raised inside
    concurrent.futures.wait while it takes the futures' locks one by one, it can leave a lock held,
    and the workers then hang on it (seen once in the test suite)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: event.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def cmd_render(args: argparse.Namespace) -> int:
    import tracer
    if args.frames:
        return _render_frames(args)
    kw, wanted = _render_kwargs(args)
    scene = _load(args.scene, args.defines)
    denoise = _denoised(args, scene)
    aovs = _with_denoise_aovs(wanted, denoise)
    if denoise:
        from tracer.denoise import FILM
        kw["film"] = FILM            # pixels with independent noise, as the denoiser expects
    compiled = _compile(scene, args.scene)
    r = scene.render
    samples = kw.get("width", r.width) * kw.get("height", r.height) * kw.get("spp", r.spp)
    progress = _Progress(not args.quiet, scene.name or "render", samples, "samples")
    stop = threading.Event()
    try:
        if args.cluster:
            from tracer import cluster
            kw.pop("threads", None)
            result = cluster.render(scene, args.cluster, passes=args.passes, tiles=args.tiles, aovs=aovs,
                                    progress=lambda f, merged: progress(f), **kw)
        elif _adaptive(args):
            from tracer.adaptive import render_adaptive
            kw["max_spp"] = kw.pop("spp", None)
            with _sigint_sets(stop):
                result = render_adaptive(compiled, threshold=args.adaptive if args.adaptive is not None else 0.0,
                                         min_spp=args.min_spp, time_limit=args.time_limit,
                                         target_error=args.target_error, budget=args.budget, aovs=aovs,
                                         cancel_event=stop, **kw)
        else:
            with _sigint_sets(stop):
                result = tracer.render(compiled, aovs=aovs, progress=progress, cancel_event=stop, **kw)
        if stop.is_set():
            raise KeyboardInterrupt
    except KeyboardInterrupt:
        progress.close()
        print("tracer: interrupted; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED
    progress.close()
    result = _finish(result, wanted, denoise)
    outputs = [args.output] if args.output else [os.path.join("renders", f"{scene.name}.exr"),
                                                 os.path.join("renders", f"{scene.name}.png")]
    outputs = _write_outputs(result, outputs, args.card_ppm, scene.render.color_management)
    w, h = result.image.shape[1], result.image.shape[0]
    print(f"rendered {scene.name} {w}x{h} {result.samples} spp ({result.integrator}) in {result.seconds:.2f} s "
          f"(scene build {compiled.build_seconds:.2f} s)" + (", denoised" if denoise else ""))
    for out in outputs:
        print(f"wrote {os.path.abspath(out)}")
    return 0


def _render_frames(args: argparse.Namespace) -> int:
    """--frames A..B: one scene file per frame (SCENE has '#' for the frame number, as the
    Blender exporter writes an animation), one image per frame; every scene is loaded and
    checked before the first frame renders."""
    import tracer
    kw, wanted = _render_kwargs(args)
    if args.card_ppm:
        raise ValueError("--card-ppm writes one image; it does not combine with --frames")
    scenes = [_load(frame_path(args.scene, f), args.defines) for f in args.frames]
    denoise = [_denoised(args, s) for s in scenes]
    aovs = _with_denoise_aovs(wanted, any(denoise))
    if any(denoise):
        from tracer.denoise import FILM
        kw["film"] = FILM
    if args.output:
        out = args.output if "#" in os.path.basename(args.output) else \
            "{0}_####{1}".format(*os.path.splitext(args.output))
        outputs = [[frame_path(out, f)] for f in args.frames]
    else:
        base = (scenes[0].name or "frame") + "_####"
        outputs = [[frame_path(os.path.join("renders", base + ext), f) for ext in (".exr", ".png")] for f in args.frames]
    progress = _Progress(not args.quiet, f"{len(scenes)} frames", len(scenes), "frames")
    written = []

    def arrived(fraction, i, result):
        written.extend(_write_outputs(_finish(result, wanted, denoise[i]), outputs[i],
                                      color_management=scenes[i].render.color_management))
        progress(fraction)
    t0 = time.perf_counter()
    try:
        if args.cluster:
            from tracer import cluster
            kw.pop("threads", None)
            cluster.render_frames(scenes, args.cluster, aovs=aovs, progress=arrived, **kw)
        else:
            for i, s in enumerate(scenes):
                arrived((i + 1) / len(scenes), i, tracer.render(s, aovs=aovs, **kw))
    except KeyboardInterrupt:
        progress.close()
        print(f"tracer: interrupted; {len(written)} files of finished frames written", file=sys.stderr)
        return EXIT_INTERRUPTED
    progress.close()
    print(f"rendered {len(scenes)} frames ({args.frames[0]}..{args.frames[-1]}) in {time.perf_counter() - t0:.2f} s")
    for out in written:
        print(f"wrote {os.path.abspath(out)}")
    return 0


def cmd_scenes(args: argparse.Namespace) -> int:
    import tracer
    for name, doc in tracer.builtin_names():
        print(f"{name:12s} {doc}")
    return 0


def _compile(scene, path: str):
    """The scene built for the core; an error the build finds (a degenerate emitter) names the file."""
    import tracer
    try:
        return tracer.compile_scene(scene)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def cmd_info(args: argparse.Namespace) -> int:
    import tracer
    from tracer.scene import types as T
    scene = _load(args.scene)
    compiled = _compile(scene, args.scene)
    st = compiled.stats()
    f = compiled.features
    rs = scene.render
    cam = scene.camera
    print(f"scene       {scene.name}")
    print(f"camera      {cam.type}" + (f", fov {cam.fov:.2f} deg ({cam.fov_axis})" if isinstance(cam, T.PerspectiveCamera) else
                                       f", {cam.projection}" if isinstance(cam, T.PanoramicCamera) else
                                       f", size {cam.size:g} m ({cam.fov_axis})"))
    print(f"render      {rs.width}x{rs.height}, {rs.spp} spp, {rs.integrator}, max depth {rs.max_depth}, "
          f"min contribution {rs.min_contribution:g}, seed {rs.seed}")
    shapes = ", ".join(f"{n} {k}" for k, n in sorted(f["shapes"].items())) or "none"
    placed = sum(f["shapes"].values())
    count = f"{len(scene.objects)}" + (f", {placed} placed (instances)" if placed != len(scene.objects) else "")
    print(f"objects     {count} ({shapes}); {st['triangles']} triangles in {st['meshes']} meshes, "
          f"{st['bvh_nodes']} BVH nodes, {st['mesh_bytes'] / 2**20:.1f} MiB")
    parts = []
    if st["world_objects"]:
        parts.append(f"{st['world_objects']} mesh objects ({st['world_triangles']} triangles) flattened into one "
                     "world-space BVH")
    others = st["bounded_objects"]
    if others:
        how = "under a top-level BVH" if st["top_level_bvh"] else "tested one by one (no top-level tree)"
        parts.append(f"{others} {'other ' if st['world_objects'] else ''}bounded objects {how}")
    if st["unbounded_objects"]:
        parts.append(f"{st['unbounded_objects']} unbounded (planes, unbounded SDFs) tested one by one")
    accel = "; ".join(parts) or "nothing to intersect"
    print(f"accel       {accel}")
    print(f"lights      {len(scene.lights)} ({', '.join(f['lights']) or 'none'})")
    print(f"materials   {len(scene.materials)} named")
    print(f"background  {f['background']}")
    from tracer.plan import plan
    steps = plan(compiled)
    print("uses        " + ("; ".join(f"{p.name} ({p.why})" for p in steps if p.used) or "local shading only"))
    print("skips       " + ("; ".join(f"{p.name} ({p.why})" for p in steps if not p.used) or "nothing"))
    print(f"build       {compiled.build_seconds:.3f} s; scene hash {compiled.hash}")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    import warnings
    from tracer.scene import SceneError
    args = _parser().parse_args(argv)
    shown = warnings.showwarning
    warnings.showwarning = lambda message, *a, **k: print(f"tracer: warning: {message}", file=sys.stderr)
    try:
        return {"render": cmd_render, "scenes": cmd_scenes, "info": cmd_info}[args.command](args)
    except (SceneError, ValueError, NotImplementedError, OSError) as e:
        print(f"tracer: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tracer: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    sys.exit(main())
