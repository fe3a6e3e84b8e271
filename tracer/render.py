"""The Python API for rendering: tracer.render(scene, ...) -> RenderResult.

Data path: Scene (tracer.scene) -> pack_scene (flat arrays) -> _core.scene
(C structs, BVHs built) -> _core.render_tile over tiles on worker threads (the
GIL released inside) -> the film's weighted sums per pixel -> RenderResult.

Determinism: a sample's random numbers depend only on (pixel, sample index,
seed), so the image is the same for any thread count or tile size.  Sample
ranges (sample_range=(begin, end)) render part of the spp budget; merge() then
combines ranges exactly (parallel Welford) into the full render.
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import os
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Optional

import numpy as np

from . import _core
from .result import (FILM_CHANNELS, FILTERED_AOVS, LIGHT_PASSES, RenderResult, assemble, develop,  # noqa: F401  (re-exported)
                     film_alpha, filtered_mean, merge)
from .scene import types as T
from .scene.loader import validate_scene
from .scene.pack import INTEGRATOR, pack_camera, pack_scene

AOVS = ("depth", "normal", "albedo", "object", "alpha", "emission", "environment") + LIGHT_PASSES
PATH_AOVS = FILTERED_AOVS   # what only the path integrator fills: the passes that add up to its image
SAMPLERS = {"stratified": 0, "independent": 1, "sobol": 2}
FILMS = ("splat", "importance")
if _core.FILM_CHANNELS != FILM_CHANNELS:      # one record, two readers: fail at import, not in a render
    raise ImportError(f"tracer._core's film has {_core.FILM_CHANNELS} channels, tracer.result {FILM_CHANNELS}: "
                      "rebuild the C core")
if _core.LOBE_PASSES != 3 * len(LIGHT_PASSES):
    raise ImportError(f"tracer._core's light passes have {_core.LOBE_PASSES} channels, tracer.result "
                      f"{3 * len(LIGHT_PASSES)}: rebuild the C core")


def pixel_filter(rs: T.RenderSettings, film: Optional[str] = None) -> tuple[tuple, float, int]:
    """The C core's filter record (kind, splat, radius, a, b) for render settings, the filter's
    radius in pixels and its splat border (how many pixels beyond its own a sample reaches:
    ceil(radius - 1/2), 0 unless splatting).  film overrides rs.film."""
    name = rs.pixel_filter
    film = film or rs.film
    if film not in FILMS:
        raise ValueError(f"film must be one of {', '.join(FILMS)}, got {film!r}")
    if name not in _core.PIXEL_FILTERS:
        raise ValueError(f"pixel_filter must be one of {', '.join(_core.PIXEL_FILTERS)}, got {name!r}")
    radius = {"box": 0.5, "gaussian": 4.0 * rs.filter_stddev, "mitchell": 2.0, "catmullrom": 2.0,
              "lanczos": float(rs.filter_lobes)}.get(name, float(rs.filter_radius))
    a, b = {"gaussian": (float(rs.filter_stddev), 0.0), "mitchell": (float(rs.filter_b), float(rs.filter_c))}.get(
        name, (0.0, 0.0))
    splat = film == "splat"
    border = max(0, int(np.ceil(radius - 0.5 - 1e-12))) if splat and name != "box" else 0
    if border > _core.FILM_MAX_BORDER:
        raise ValueError(f"the {name} pixel filter's radius {radius:g} px is wider than a splat may reach "
                         f"({_core.FILM_MAX_BORDER + 0.5:g} px)")
    return (_core.PIXEL_FILTERS.index(name), int(splat), radius if name in ("tent", "lanczos", "blackman_harris")
            else 0.0, a, b), radius, border


@dataclass
class CompiledScene:
    """A scene turned into C structures with its BVHs built; reusable across renders."""
    scene: T.Scene
    handle: object
    features: dict
    build_seconds: float
    hash: str
    geometry: str = ""   # scene_hashes' second: all but the materials and textures (compile_materials)
    records: Optional[np.ndarray] = None   # the C core's object rows -> scene.objects (None: the same)

    def object_of(self, rows: np.ndarray) -> np.ndarray:
        """The scene objects (indices into scene.objects) of the C core's object rows; -1 stays -1
        (an object with instances is a row a placement)."""
        if self.records is None:
            return rows
        r = np.asarray(rows)
        hit = r >= 0
        out = np.where(hit, self.records[np.where(hit, r, 0).astype(np.int64)], -1)
        return out.astype(r.dtype)

    def stats(self) -> dict:
        return _core.stats(self.handle)


def scene_hashes(packed) -> tuple[str, str]:
    """(SHA-256 of what the C core renders, of all of it but the materials and textures), each 16
    hex digits, in one pass over the arrays: two scenes that render the same have the same first
    hash whatever their names and file paths; the second is what compile_materials compares (the
    packed objects, lights, world, meshes, images, SDFs, height fields and how many materials
    there are: the objects index them)."""
    g = hashlib.sha256()
    for a in (packed.objects, packed.lights, packed.background, packed.ambient):
        g.update(np.ascontiguousarray(a).tobytes())
    for mesh in packed.meshes:
        for a in mesh:
            for b in (a if isinstance(a, list) else [a]):     # the attribute slots are a list
                g.update(b"-" if b is None else np.ascontiguousarray(b).tobytes())
    for px, _, _ in packed.images:
        g.update(np.ascontiguousarray(px).tobytes())
    for part in list(packed.sdfs) + list(packed.heightfields):   # programs, grids and settings
        for a in part:
            g.update(b"-" if a is None else np.ascontiguousarray(a).tobytes())
    g.update(f"materials {len(packed.materials)}".encode())
    geometry = g.hexdigest()
    h = hashlib.sha256(geometry.encode())
    for a in (packed.materials, packed.textures, packed.nodes):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16], geometry[:16]


def scene_hash(packed) -> str:
    """SHA-256 of what the C core renders (scene_hashes' first)."""
    return scene_hashes(packed)[0]


# The path tracer's sampling choices (tracer/csrc/scene.h, TR_EST_*), by the name
# compile_scene's estimator_off takes: each can be switched back to the plain strategy it
# replaced, for the estimator benchmark's on-vs-off rows.  Every combination is unbiased.
ESTIMATOR_CHOICES = {
    "sphere_cone": 1,          # sphere emitters by the cone they subtend (off: uniform by area)
    "power_selection": 2,      # the light by estimated power (off: uniformly)
    "constant_world_bsdf": 4,  # a constant world beside other lights left to BSDF sampling (off: light-sampled too)
    "visible_normals": 8,      # GGX and Beckmann microfacets from the visible normals (off: from D cos)
    "lobe_albedo": 16,         # principled's lobes by estimated albedo (off: Mitsuba's odds)
    "solid_angle": 32,         # mesh emitters of few triangles by their solid angle (off: by area)
    "facing_lights": 64,       # a reflecting surface's light choice skips lights behind it (off: weighs them)
    "environment_share": 128,  # an environment map takes half of the light choice (off: by its power)
    "light_tree": 256,         # past 64 lights, the choice walks a light tree (off: by power alone)
}


def estimator_mask(off) -> int:
    """The TR_EST_* bits of the choices named in `off` (names of ESTIMATOR_CHOICES)."""
    mask = 0
    for name in off:
        if name not in ESTIMATOR_CHOICES:
            raise ValueError(f"estimator_off: unknown choice {name!r} (one of {', '.join(ESTIMATOR_CHOICES)})")
        mask |= ESTIMATOR_CHOICES[name]
    return mask


def compile_scene(scene: T.Scene, validate: bool = True, flatten: bool | str = True,
                  direct_limit: int = 4, skip_uv: bool = True, skip_unread: bool = True,
                  estimator_off=()) -> CompiledScene:
    """Check the scene, pack it for the C core and build its BVHs.  flatten: put the mesh objects
    that are the only users of their mesh into one world-space BVH (the default; False keeps one
    BVH per mesh under a top-level tree, for comparison: the image is the same to float rounding
    of the world-space vertices; a mesh far from the origin for its size stays in its own space
    either way, and "always" flattens it too, to measure what that rule saves: docs/robustness.md).  direct_limit: a scene with this many bounded objects or fewer
    tests them one by one instead of walking the top-level tree (0: always walk it; the hits
    are the same).  skip_uv: spheres whose material and emission read no texture coordinates or
    tangents (no textures, no anisotropy) skip computing them at their hits (False computes them
    everywhere, for comparison: the image is bit-identical; `intersect` returns uv either way).
    skip_unread: the path tracer does not form the stratified numbers of a bounce that its light
    or its material does not read (one light: which light; a point or spot light: where on it; a
    Lambertian: which lobe); their random numbers are still drawn, so False gives the same image
    to the bit, only slower.  estimator_off: names of ESTIMATOR_CHOICES switched back to the
    strategy each replaced (the benchmarks' on-vs-off rows; the image's mean is the same)."""
    if validate:
        validate_scene(scene)
    t0 = time.perf_counter()
    packed = pack_scene(scene)
    off = estimator_mask(estimator_off)
    if flatten not in (True, False, "always"):
        raise ValueError(f"flatten: True, False or 'always', not {flatten!r}")
    flat = 2 if flatten == "always" else int(bool(flatten))
    handle = _core.scene(*packed.args(), flat, int(direct_limit), bool(skip_uv), bool(skip_unread), off)
    digest, geometry = scene_hashes(packed)
    return CompiledScene(scene=scene, handle=handle, features=packed.features,
                         build_seconds=time.perf_counter() - t0, hash=f"{digest}-est{off}" if off else digest,
                         geometry=geometry, records=packed.records)


def compile_materials(base: CompiledScene, scene: T.Scene, validate: bool = True) -> Optional[CompiledScene]:
    """The scene compiled over base's geometry when the two differ in their materials and textures
    alone (the same packed objects, meshes, lights, images and world, the same number of
    materials): the C core builds no BVH and shares base's, which stays alive as long as the
    result; None when anything else differs (then compile_scene).  The Rendered viewport's restart
    after a material edit (addon/viewport.py) takes this path; the render is the same as
    compile_scene's to the bit (tested)."""
    if validate:
        validate_scene(scene)
    t0 = time.perf_counter()
    packed = pack_scene(scene)
    digest, geometry = scene_hashes(packed)
    if not base.geometry or geometry != base.geometry:
        return None
    handle = _core.scene_materials(base.handle, packed.materials, packed.textures, packed.nodes)
    suffix = base.hash[len(base.hash.split("-est")[0]):]       # base's estimator choices, which it keeps
    return CompiledScene(scene=scene, handle=handle, features=packed.features,
                         build_seconds=time.perf_counter() - t0, hash=digest + suffix, geometry=geometry,
                         records=packed.records)


def image_memory_limit() -> int:
    env = os.environ.get("TRACER_MAX_IMAGE_GIB")
    if env:
        return int(float(env) * 2**30)
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") * 0.5)
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


# the hashes of compiled scenes check_physically_based passed: what the C core renders is the same
# for the same hash, so the progressive passes of one render (and a viewport's) check it once, not
# 10,000 instances' materials per pass
_PATH_CHECKED: set = set()


def check_physically_based(scene: T.Scene) -> None:
    """The path integrator needs radiometric materials and lights; say which part is not."""
    for i, o in enumerate(scene.objects):
        m = scene.materials.get(o.material, None) if isinstance(o.material, str) else o.material
        if m is None and o.material == "default":
            m = T.PhongMaterial()
        if not isinstance(m, T.PBR_MATERIALS):
            raise ValueError(f"objects[{i}] ({o.name or o.shape.type}): the path integrator needs a physically based "
                             f"material (diffuse, conductor, roughconductor, dielectric), not {m.type}")
    for i, l in enumerate(scene.lights):
        if l.type in ("rect", "sphere"):
            raise ValueError(f"lights[{i}]: {l.type} lights are the Whitted tracer's jittered lights; for path "
                             "tracing give an object an emitter (objects[].emitter.radiance)")
        if getattr(l, "falloff", "inverse_square") != "inverse_square":
            raise ValueError(f"lights[{i}]: the path integrator needs the physical inverse_square falloff")


def scaled_region(region: tuple[int, int, int, int], w0: int, h0: int, w: int, h: int) -> tuple[int, int, int, int]:
    """A scene's crop window (render.region, in its width w0 x height h0) for a w x h render of it:
    the same window, its corners scaled and rounded (at least one pixel)."""
    x0, y0, x1, y1 = region
    if (w, h) == (w0, h0):
        return tuple(int(v) for v in region)
    X0, Y0 = int(round(x0 * w / w0)), int(round(y0 * h / h0))
    return X0, Y0, max(int(round(x1 * w / w0)), X0 + 1), max(int(round(y1 * h / h0)), Y0 + 1)


def render(scene: T.Scene | CompiledScene, *, width: Optional[int] = None, height: Optional[int] = None,
           spp: Optional[int] = None, integrator: Optional[str] = None, max_depth: Optional[int] = None,
           min_contribution: Optional[float] = None, seed: Optional[int] = None,
           sampler: Optional[str] = None, rr_depth: Optional[int] = None,
           threads: Optional[int] = None, aovs: Iterable[str] = (),
           sample_range: Optional[tuple[int, int]] = None, tile_size: int = 8,
           region: Optional[tuple[int, int, int, int]] = None,
           progress: Optional[Callable[[float], None]] = None,
           cancel: Optional[Callable[[], bool]] = None,
           cancel_event: Optional[threading.Event] = None,
           mask: Optional[np.ndarray] = None, film: Optional[str] = None) -> RenderResult:
    """Render a scene.  Keyword arguments override the scene's `render` settings.

    progress(fraction) is called from the calling thread as tiles finish; cancel() is
    polled every 10 ms (and cancel_event checked), the C core checks the flag before every
    pixel, so the render stops well within 100 ms, returning a result with cancelled=True
    whose unfinished tiles are zero.  region=(x0, y0, x1, y1) renders only that crop window
    of the width x height image (the pixels are the same as in the full render) and returns
    images of the window's size, with result.region set (default: the scene's render.region,
    scaled to width x height).  mask (height, width), bool: only the
    pixels where it is set are sampled (the others get no samples of their own; with a splatting
    filter the sampled pixels' samples still reach them); tracer.adaptive's passes use it, with
    film "importance".
    film ("splat" or "importance") overrides the scene's render.film (tracer/csrc/film.h).

    Splatting: a sample reaches the pixels within the filter's radius, so the tiles lie on one
    grid over the image, at least two splat borders wide, and run in four phases by the
    parity of their column and row: tiles of one phase never touch the same pixel, and every
    pixel's sums are added in one order whatever the thread count (the same image to the bit).
    A region renders the pixels within a border around it too, so its pixels are the full
    render's, to the bit.
    """
    compiled = scene if isinstance(scene, CompiledScene) else compile_scene(scene)
    sc = compiled.scene
    rs = sc.render
    width = int(rs.width if width is None else width)
    height = int(rs.height if height is None else height)
    if region is None and rs.region is not None:
        region = scaled_region(rs.region, rs.width, rs.height, width, height)
    spp = int(rs.spp if spp is None else spp)
    integrator = integrator or rs.integrator
    sampler = sampler or rs.sampler
    if sampler not in SAMPLERS:
        raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    max_depth = rs.max_depth if max_depth is None else int(max_depth)
    min_contribution = rs.min_contribution if min_contribution is None else float(min_contribution)
    seed = rs.seed if seed is None else int(seed)
    if integrator not in INTEGRATOR:
        raise ValueError(f"integrator must be one of {', '.join(INTEGRATOR)}, got {integrator!r}")
    if integrator == "path" and compiled.hash not in _PATH_CHECKED:
        check_physically_based(sc)
        _PATH_CHECKED.add(compiled.hash)
    rr_depth = int(rs.rr_depth if rr_depth is None else rr_depth)
    if rr_depth < 1:
        raise ValueError(f"rr_depth must be >= 1, got {rr_depth}")
    if width < 1 or height < 1 or width * height > (1 << 30):
        raise ValueError(f"bad image size {width}x{height}")
    if not 1 <= spp <= (1 << 24):
        raise ValueError(f"spp must be in [1, 2^24], got {spp}")
    if not 0 <= max_depth <= 1024:
        raise ValueError(f"max_depth must be in [0, 1024], got {max_depth}")
    if not (min_contribution >= 0 and np.isfinite(min_contribution)):
        raise ValueError(f"min_contribution must be >= 0, got {min_contribution}")
    if not 0 <= seed < 2 ** 64:
        raise ValueError(f"seed must be in [0, 2^64), got {seed}")
    begin, end = sample_range if sample_range is not None else (0, spp)
    if not 0 <= begin < end <= spp:
        raise ValueError(f"sample_range must satisfy 0 <= begin < end <= spp, got {(begin, end)}")
    if region is not None:
        x0, y0, x1, y1 = (int(v) for v in region)
        if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
            raise ValueError(f"region must satisfy 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height "
                             f"for a {width}x{height} image, got {tuple(region)}")
        region = (x0, y0, x1, y1)
    aovs = tuple(aovs)
    for a in aovs:
        if a not in AOVS:
            raise ValueError(f"unknown AOV {a!r} (known: {', '.join(AOVS)})")
    path_only = [a for a in aovs if a in PATH_AOVS]
    if integrator != "path" and path_only:
        import warnings
        warnings.warn(f"the {', '.join(path_only)} AOVs are the path integrator's: zero with {integrator!r}",
                      stacklevel=2)
    want_lobes = any(a in LIGHT_PASSES for a in aovs)
    fspec, _, border = pixel_filter(rs, film)
    # the rendered window: the region and the pixels whose samples splat into it
    win = region or (0, 0, width, height)
    sw = (max(0, win[0] - border), max(0, win[1] - border), min(width, win[2] + border), min(height, win[3] + border))
    npx = (win[2] - win[0]) * (win[3] - win[1])
    nsw = (sw[2] - sw[0]) * (sw[3] - sw[1])
    need = (nsw * 8 * FILM_CHANNELS   # the film and the filtered passes cover the window and its border
            + nsw * 4 * (3 * ("emission" in aovs) + 3 * ("environment" in aovs) + 3 * len(LIGHT_PASSES) * want_lobes)
            + npx * 4 * (6 + 3 * ("normal" in aovs) + 3 * ("albedo" in aovs) + ("depth" in aovs) + ("object" in aovs)
                         + ("alpha" in aovs)))
    limit = image_memory_limit()
    if need > limit:
        raise ValueError(f"a {width}x{height} render needs {need / 2**30:.1f} GiB for its image buffers, more "
                         f"than the limit of {limit / 2**30:.1f} GiB (half the machine's memory; set "
                         f"TRACER_MAX_IMAGE_GIB to change it)")
    threads = int(threads or os.cpu_count() or 1)
    if threads < 1:
        raise ValueError(f"threads must be >= 1, got {threads}")
    camera = pack_camera(sc.camera, width, height)

    # the C core indexes the full image; np.zeros/np.empty pages outside the window are never touched
    crop = (slice(win[1], win[3]), slice(win[0], win[2]))

    def filled(shape, value, dtype=np.float32, window=win):
        # written here, once per page of the window the C core touches (the rest of the image it
        # never reads): np.zeros' lazily mapped pages would fault twice each in the C core (a read
        # maps the shared zero page, the write copies it) from both threads at once, which cost a
        # 960x540 render call 0.15 s before its first sample
        a = np.empty(shape, dtype)
        if window == (0, 0, width, height):
            a.fill(value)
        else:
            a[window[1]:window[3], window[0]:window[2]] = value
        return a
    film_buf = filled((height, width, FILM_CHANNELS), 0.0, np.float64, sw)
    bufs = {
        "depth": filled((height, width), np.inf) if "depth" in aovs else None,
        "normal": filled((height, width, 3), 0.0) if "normal" in aovs else None,
        "albedo": filled((height, width, 3), 0.0) if "albedo" in aovs else None,
        # the passes that add up to the image: sums of w x splatted as the image's samples are (over
        # the window and its border, as the film), divided by the film's sum w below
        "emission": filled((height, width, 3), 0.0, window=sw) if "emission" in aovs else None,
        "environment": filled((height, width, 3), 0.0, window=sw) if "environment" in aovs else None,
        "object": filled((height, width), -1.0) if "object" in aovs else None,
        "lobes": filled((height, width, 3 * len(LIGHT_PASSES)), 0.0, window=sw) if want_lobes else None,
    }
    if mask is not None:
        mask = np.ascontiguousarray(mask, np.uint8)
        if mask.shape != (height, width):
            raise ValueError(f"mask must be ({height}, {width}), got {mask.shape}")
    flag = np.zeros(1, np.int32)
    size = max(1, int(tile_size), 2 * border)
    phases = [[], [], [], []] if border else [[]]
    for ty in range(sw[1] // size, (sw[3] + size - 1) // size):
        for tx in range(sw[0] // size, (sw[2] + size - 1) // size):
            t = (max(tx * size, sw[0]), max(ty * size, sw[1]), min((tx + 1) * size, sw[2]), min((ty + 1) * size, sw[3]))
            if mask is None or mask[t[1]:t[3], t[0]:t[2]].any():
                phases[(tx & 1) + 2 * (ty & 1) if border else 0].append(t)
    n_tiles = sum(len(p) for p in phases)
    t0 = time.perf_counter()
    integ = INTEGRATOR[integrator]
    flags = integ | (SAMPLERS[sampler] << 8) | (int(bool(rs.film_transparent)) << 10) | (int(bool(rs.hide_emitters)) << 11)
    light_paths = (int(rs.diffuse_bounces), int(rs.glossy_bounces), int(rs.transmission_bounces),
                   int(rs.transparent_bounces), float(rs.clamp_direct), float(rs.clamp_indirect),
                   bool(rs.transparent_shadows))

    cancelled = False
    done_before = 0
    reported = 0
    for tiles in phases:
        if not tiles or cancelled:
            continue
        # one shared queue of tiles in the C core: each thread takes the next tile until none is
        # left (no Python call per tile, so the tiles can be small and the threads finish together)
        queue = np.ascontiguousarray(np.array(tiles, np.int32).reshape(-1, 4))
        counter = np.zeros(2, np.int32)   # next tile, tiles done

        def work(queue=queue, counter=counter):
            return _core.render_tile(compiled.handle, camera, width, height, 0, 0, 0, 0, spp, begin, end,
                                     seed, flags, max_depth, min_contribution, film_buf, bufs["depth"],
                                     bufs["normal"], bufs["albedo"], bufs["object"], flag, rr_depth, fspec, mask,
                                     queue, counter, "alpha" in aovs, light_paths, bufs["emission"],
                                     bufs["environment"], bufs["lobes"])

        n_workers = max(1, min(threads, len(tiles)))
        with cf.ThreadPoolExecutor(max_workers=n_workers) as pool:
            pending = {pool.submit(work) for _ in range(n_workers)}
            try:
                while pending:
                    finished, pending = cf.wait(pending, timeout=0.01, return_when=cf.FIRST_COMPLETED)
                    for f in finished:
                        cancelled |= bool(f.result())
                    done = done_before + int(counter[1])
                    if progress and done != reported:
                        reported = done
                        progress(done / max(n_tiles, 1))
                    if not cancelled and ((cancel and cancel()) or (cancel_event and cancel_event.is_set())):
                        flag[0] = 1
                        cancelled = True
            except BaseException:
                flag[0] = 1  # Ctrl-C or an error: stop the workers at their next pixel
                raise
        done_before += len(tiles)
    if region:
        film_buf = film_buf[crop].copy()
        bufs = {k: None if v is None else v[crop].copy() for k, v in bufs.items()}
    for k in ("emission", "environment", "lobes"):
        if bufs[k] is not None:
            bufs[k] = filtered_mean(bufs[k], film_buf)
    lobes = bufs.pop("lobes")
    out = {k: v for k, v in bufs.items() if v is not None}
    if "object" in out:
        out["object"] = compiled.object_of(out["object"])
    if lobes is not None:      # the C core's channels: per kind, direct, indirect, colour (RGB each)
        out.update({name: np.ascontiguousarray(lobes[..., 3 * i:3 * i + 3]) for i, name in enumerate(LIGHT_PASSES)
                    if name in aovs})
    mean, m2, alpha = develop(film_buf, end - begin, alpha=True)
    if "alpha" in aovs:
        out["alpha"] = alpha
    return RenderResult(image=mean, m2=m2, samples=end - begin, spp=spp, sample_range=(begin, end),
                        aovs=out, seconds=time.perf_counter() - t0, integrator=integrator, seed=seed,
                        scene_hash=compiled.hash, cancelled=cancelled, region=region, film=film_buf)


RAY_LIMIT = 1e30  # the largest origin or direction component a query takes (m): far inside float's range


def _rays(origins, directions) -> tuple[np.ndarray, np.ndarray]:
    """The query's rays as (n, 3) float64 arrays; a ValueError names the first ray that is not
    one: a non-finite or out-of-range component, or a zero direction."""
    o = np.ascontiguousarray(origins, np.float64).reshape(-1, 3)
    d = np.ascontiguousarray(directions, np.float64).reshape(-1, 3)
    if o.shape != d.shape:
        raise ValueError("origins and directions must have the same shape")
    if _core.rays_valid(o, d, RAY_LIMIT):                            # one pass in C; numpy words the error
        return o, d
    for name, a in (("origins", o), ("directions", d)):
        bad = ~(np.abs(a) <= RAY_LIMIT).all(axis=1)                  # NaN fails the comparison too
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{name}[{i}] = {a[i].tolist()}: components must be finite and within "
                             f"+-{RAY_LIMIT:g} ({int(bad.sum())} such rays)")
    zero = ~d.any(axis=1)
    if zero.any():
        i = int(np.flatnonzero(zero)[0])
        raise ValueError(f"directions[{i}] is zero ({int(zero.sum())} such rays)")
    return o, d


def intersect(scene: T.Scene | CompiledScene, origins: np.ndarray, directions: np.ndarray,
              tmin: float = 0.0, tmax: float = np.inf, detail: bool = False,
              interleave: bool = False) -> dict[str, np.ndarray]:
    """Closest hits of a batch of rays: dict of t (inf on a miss), object (the index in
    scene.objects, -1 on a miss), instance (which of the object's instances, 0 for an object placed
    once), prim, uv, normal (shading); with detail=True also p (hit point), ng (geometric normal) and err (the hit
    point's error bound, which spawned rays are offset by).  Origins and directions must be
    finite, within +-RAY_LIMIT, directions nonzero (a ValueError names the first ray that is
    not).  The rays walk each mesh's BVH one at a time; interleave=True walks eight of them side
    by side, each prefetching its next node while the others take their turn (runs of rays from
    one origin still go one at a time): the same hits to the bit.  That gained random rays on an
    Intel Xeon (1.15-1.26x) but lost diffuse bounces there (0.92-0.96x), and random and diffuse
    rays alike on an AMD EPYC (0.80-0.87x; docs/benchmarks.md), hence off by default."""
    compiled = scene if isinstance(scene, CompiledScene) else compile_scene(scene)
    o, d = _rays(origins, directions)
    n = len(o)
    out = {"t": np.empty(n), "object": np.empty(n, np.int32), "prim": np.empty(n, np.int32),
           "uv": np.empty((n, 2)), "normal": np.empty((n, 3))}
    extra = (None, None, None)
    if detail:
        out.update(p=np.empty((n, 3)), ng=np.empty((n, 3)), err=np.empty(n))
        extra = (out["p"], out["ng"], out["err"])
    _core.intersect(compiled.handle, o, d, float(tmin), float(tmax), out["t"], out["object"], out["prim"],
                    out["uv"], out["normal"], *extra, int(bool(interleave)))
    rows = out["object"]                 # the C core's rows -> scene objects, and which placement
    if compiled.records is None:
        out["instance"] = np.where(rows >= 0, 0, -1).astype(np.int32)
    else:
        out["object"] = compiled.object_of(rows)
        starts = np.searchsorted(compiled.records, np.arange(len(compiled.scene.objects)))
        out["instance"] = np.where(rows >= 0, rows - starts[np.maximum(out["object"], 0)], -1).astype(np.int32)
    return out


def spawn_origins(p: np.ndarray, ng: np.ndarray, directions: np.ndarray, err: np.ndarray) -> np.ndarray:
    """The origins the integrators give rays leaving hit points p (tracer/csrc/core.h)."""
    p = np.ascontiguousarray(p, np.float64).reshape(-1, 3)
    out = np.empty_like(p)
    _core.offset_origin(p, np.ascontiguousarray(ng, np.float64).reshape(-1, 3),
                        np.ascontiguousarray(directions, np.float64).reshape(-1, 3),
                        np.ascontiguousarray(err, np.float64).ravel(), out)
    return out


def occluded(scene: T.Scene | CompiledScene, origins: np.ndarray, directions: np.ndarray,
             tmin: float = 0.0, tmax: float = np.inf, interleave: bool = False) -> np.ndarray:
    """Whether anything lies along each ray within (tmin, tmax) (interleave: as intersect)."""
    compiled = scene if isinstance(scene, CompiledScene) else compile_scene(scene)
    o, d = _rays(origins, directions)
    out = np.zeros(len(o), bool)
    _core.occluded(compiled.handle, o, d, float(tmin), float(tmax), out, int(bool(interleave)))
    return out
