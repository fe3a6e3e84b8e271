"""Rendering on a Dask cluster: sample passes, image tiles and frames as independent tasks.

    tracer render SCENE --cluster ADDRESS [--passes K] [--tiles N]   # ADDRESS: tcp://host:8786 or local:N
    tracer render 'anim/shot_####.json' --frames 1..250 --cluster ADDRESS -o 'out/shot_####.exr'
    tracer.cluster.render(scene, "local:2", passes=8, tiles=4)
    tracer.cluster.render_frames([scene1, scene2, ...], "tcp://scheduler:8786")

No home-made scheduler: Dask distributed schedules the tasks, reruns those of a worker that
dies, and shows them on its dashboard.  A render is split into `passes` sample ranges of the
same spp budget (the random stream of a sample depends only on pixel, sample index and
seed, so the ranges never overlap) times `tiles` crop windows of the image, each task
rendered by a worker with all its threads.  Passes of a window merge exactly with the
parallel Welford formula (tracer.merge) as they arrive, so the image equals the
single-machine render of the same seed and spp up to float summation order (tests check
rtol 1e-5); windows are pasted (tracer.assemble), so tiles alone give it bit for bit.
The scene travels once per worker (scattered, meshes as numpy arrays) and is compiled once
per worker.  A scene that fails on a worker stops the job with the worker's error message.

What each mode scales with: passes cut the time of a high-spp still (each task still
builds nothing: the scene is compiled once per worker); tiles cut the time of a frame
whose spp is low but whose pixels are many, and the memory a worker needs for its image
buffers; frames scale an animation with no merging at all.  Each task costs a few
milliseconds of scheduling (measured by `python -m validation bench cluster`).

Starting a cluster on several machines: `dask scheduler` on one machine (it prints its
address, port 8786 by default), `dask worker tcp://SCHEDULER:8786 --nthreads 1 --nworkers 1`
on each render machine (one worker per machine: the tracer uses all of its cores itself);
every worker needs this package installed (`pip install .` of the same version).
"""
from __future__ import annotations

import threading
import time
from dataclasses import replace
from typing import Callable, Optional, Sequence

import numpy as np

from .result import RenderResult, assemble, merge
from .scene import types as T

_COMPILED: dict[int, object] = {}   # id(scene) -> CompiledScene, on a worker
_LOCK = threading.Lock()


def _compiled(scene: T.Scene):
    # the scattered scene is deserialised once per worker: compile it once too (the cache
    # holds the scene, so its id cannot be reused while the entry lives)
    from .render import compile_scene
    key = id(scene)
    with _LOCK:
        if key not in _COMPILED:
            if len(_COMPILED) > 8:
                _COMPILED.clear()
            _COMPILED[key] = compile_scene(scene)
        return _COMPILED[key]


def _render_part(scene: T.Scene, sample_range: tuple[int, int], kwargs: dict) -> RenderResult:
    from .render import render
    return render(_compiled(scene), sample_range=sample_range, **kwargs)


def client_for(address: str):
    """A dask.distributed Client: `local:N` starts a LocalCluster of N single-threaded worker
    processes (each renders with all the machine's cores; use N = 1 on one machine)."""
    from distributed import Client, LocalCluster
    if address.startswith("local:"):
        n = int(address.split(":", 1)[1])
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        client._tracer_cluster = cluster
        return client
    return Client(address)


def split_tiles(width: int, height: int, n: int) -> list[tuple[int, int, int, int]]:
    """n crop windows (x0, y0, x1, y1) covering the image: a rows x cols grid with
    rows * cols = n, the factorisation whose tiles are closest to square."""
    n = max(1, min(int(n), width * height))
    best = None
    for rows in range(1, n + 1):
        if n % rows:
            continue
        cols = n // rows
        if rows > height or cols > width:
            continue
        aspect = (width / cols) / (height / rows)
        score = abs(np.log(aspect))
        if best is None or score < best[0]:
            best = (score, rows, cols)
    if best is None:                      # n is prime and larger than a side: strips of rows
        rows, cols = min(n, height), 1
    else:
        _, rows, cols = best
    ys = np.linspace(0, height, rows + 1).round().astype(int)
    xs = np.linspace(0, width, cols + 1).round().astype(int)
    return [(int(xs[c]), int(ys[r]), int(xs[c + 1]), int(ys[r + 1])) for r in range(rows) for c in range(cols)]


def _sample_ranges(spp: int, passes: int) -> list[tuple[int, int]]:
    passes = max(1, min(int(passes), spp))
    bounds = np.unique(np.linspace(0, spp, passes + 1).astype(int))
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _arrivals(futures, cancel: Optional[Callable[[], bool]]):
    """Yield futures as they finish; with cancel, poll it every 50 ms and stop (cancelling
    what is still pending) once it returns True."""
    from distributed import as_completed, wait
    if cancel is None:
        yield from as_completed(list(futures))
        return
    pending = set(futures)
    while pending:
        try:
            finished, pending = wait(pending, timeout=0.05, return_when="FIRST_COMPLETED")
        except TimeoutError:
            finished = set()
        yield from finished
        if pending and cancel():
            for f in pending:
                f.cancel()
            return


def render(scene: T.Scene, address_or_client, *, passes: int = 8, tiles: int = 1,
           progress: Optional[Callable[[float, RenderResult], None]] = None,
           cancel: Optional[Callable[[], bool]] = None, **kwargs) -> RenderResult:
    """Render `scene` as `passes` sample ranges x `tiles` crop windows, one Dask task each.

    progress(fraction, merged) is called as each task's result arrives, with the image so
    far: every window holds the merge of its passes that have arrived (windows with none
    are zero; merged.samples is the fewest any window has).  Tiles alone (passes=1) give the
    single-machine image bit for bit; passes merge up to float summation order.  cancel()
    is polled every 50 ms; once it is true the pending tasks are cancelled and the image so
    far comes back with cancelled=True."""
    if scene.render.region is not None:
        raise ValueError("render.region: a crop window is not rendered on a cluster (render it locally)")
    own = isinstance(address_or_client, str)
    client = client_for(address_or_client) if own else address_or_client
    try:
        rs = scene.render
        spp = int(kwargs.get("spp") or rs.spp)
        width = int(kwargs.get("width") or rs.width)
        height = int(kwargs.get("height") or rs.height)
        kwargs.update(spp=spp, width=width, height=height)
        ranges = _sample_ranges(spp, passes)
        windows = split_tiles(width, height, tiles)
        remote = client.scatter(scene, broadcast=True, hash=False)   # a fresh key: no race with a release
        tag = f"{id(scene):x}-{time.monotonic_ns():x}"
        futures = {}
        for w in windows:
            for r in ranges:
                kw = dict(kwargs, region=w if len(windows) > 1 else None)
                key = f"tracer-{tag}-tile{w[0]}.{w[1]}-samples{r[0]}.{r[1]}"
                futures[client.submit(_render_part, remote, r, kw, pure=False, key=key)] = w
        by_window: dict[tuple, RenderResult] = {}
        done = 0
        merged: Optional[RenderResult] = None

        def image_so_far() -> RenderResult:
            if len(windows) == 1 and by_window:
                return next(iter(by_window.values()))
            m = assemble(by_window.values(), width, height)
            return m if len(by_window) == len(windows) else replace(m, samples=0, sample_range=(0, 0))
        for fut in _arrivals(futures, cancel):
            part = fut.result()      # re-raises the worker's exception, with its message
            w = futures[fut]
            by_window[w] = part if w not in by_window else merge(by_window[w], part)
            done += 1
            if progress:
                merged = image_so_far()
                progress(done / len(futures), merged)
        if done < len(futures):          # cancelled
            if not by_window:
                zero = np.zeros((height, width, 3), np.float32)
                return RenderResult(image=zero, m2=zero.copy(), samples=0, spp=spp, sample_range=(0, 0),
                                    integrator=kwargs.get("integrator") or rs.integrator,
                                    seed=int(kwargs.get("seed") or rs.seed), cancelled=True)
            return replace(image_so_far(), cancelled=True)
        return merged if merged is not None else image_so_far()
    finally:
        if own:
            close_client(client)


def _render_frame(scene: T.Scene, kwargs: dict) -> RenderResult:
    from .render import render
    return render(scene, **kwargs)


def render_frames(scenes: Sequence[T.Scene], address_or_client, *,
                  progress: Optional[Callable[[float, int, RenderResult], None]] = None,
                  **kwargs) -> list[RenderResult]:
    """One task per frame (a scene per frame, as the Blender exporter writes them); the
    results come back in frame order.  progress(fraction, index, result) is called as each
    frame arrives (in whatever order the cluster finishes them)."""
    from distributed import as_completed
    own = isinstance(address_or_client, str)
    client = client_for(address_or_client) if own else address_or_client
    try:
        tag = f"{time.monotonic_ns():x}"
        futures = {client.submit(_render_frame, s, kwargs, pure=False, key=f"tracer-frame-{tag}-{i}"): i
                   for i, s in enumerate(scenes)}
        out: list[Optional[RenderResult]] = [None] * len(futures)
        for k, fut in enumerate(as_completed(list(futures)), 1):
            i = futures[fut]
            out[i] = fut.result()
            if progress:
                progress(k / len(futures), i, out[i])
        return out
    finally:
        if own:
            close_client(client)


def close_client(client) -> None:
    """Close a client made by client_for, and its LocalCluster if it started one."""
    cluster = getattr(client, "_tracer_cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()
