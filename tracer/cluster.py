"""Rendering on a Dask cluster: sample passes and frames as independent tasks.

    tracer render SCENE --cluster ADDRESS [--passes K]       # ADDRESS: tcp://host:8786 or local:N
    tracer.cluster.render(scene, "local:2", passes=8)
    tracer.cluster.render_frames([scene1, scene2, ...], "tcp://scheduler:8786")

No home-made scheduler: Dask distributed schedules the tasks, reruns those of a worker that
dies, and shows them on its dashboard.  A render is split into `passes` sample ranges of the
same spp budget (the random stream of a sample depends only on pixel, sample index and
seed, so the ranges never overlap), each rendered by a worker with all its threads; the
results merge exactly with the parallel Welford formula (tracer.merge) as they arrive, so
the merged image equals the single-machine render of the same seed and spp up to float
summation order (tests/test_cluster.py checks rtol 1e-5).  The scene travels once per
worker (scattered, meshes as numpy arrays) and is compiled once per worker.  A scene that
fails on a worker stops the job with the worker's error message.

Starting a cluster on several machines: `dask scheduler` on one machine (it prints its
address, port 8786 by default), `dask worker tcp://SCHEDULER:8786 --nthreads 1 --nworkers 1`
on each render machine (one worker per machine: the tracer uses all of its cores itself);
every worker needs this package installed (`pip install .` of the same version).
"""
from __future__ import annotations

import threading
from typing import Callable, Optional, Sequence

import numpy as np

from .render import CompiledScene, RenderResult, compile_scene, merge
from .render import render as render_local
from .scene import types as T

_COMPILED: dict[int, CompiledScene] = {}
_LOCK = threading.Lock()


def _compiled(scene: T.Scene) -> CompiledScene:
    # the scattered scene is deserialised once per worker: compile it once too
    key = id(scene)
    with _LOCK:
        if key not in _COMPILED:
            if len(_COMPILED) > 8:
                _COMPILED.clear()
            _COMPILED[key] = compile_scene(scene)
        return _COMPILED[key]


def _render_part(scene: T.Scene, sample_range: tuple[int, int], kwargs: dict) -> RenderResult:
    return render_local(_compiled(scene), sample_range=sample_range, **kwargs)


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


def render(scene: T.Scene, address_or_client, *, passes: int = 8, progress: Optional[Callable[[float, RenderResult], None]] = None,
           **kwargs) -> RenderResult:
    """Render `scene` as `passes` sample-range tasks on the cluster; progress(fraction, merged)
    is called as each pass arrives (the merged image so far)."""
    from distributed import as_completed
    own = isinstance(address_or_client, str)
    client = client_for(address_or_client) if own else address_or_client
    try:
        spp = int(kwargs.get("spp") or scene.render.spp)
        kwargs["spp"] = spp
        passes = max(1, min(int(passes), spp))
        bounds = np.unique(np.linspace(0, spp, passes + 1).astype(int))
        ranges = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        remote = client.scatter(scene, broadcast=True)
        futures = [client.submit(_render_part, remote, r, kwargs, pure=False, key=f"tracer-pass-{r[0]}-{r[1]}-{id(scene)}")
                   for r in ranges]
        merged: Optional[RenderResult] = None
        done = 0
        for fut in as_completed(futures):
            part = fut.result()      # re-raises the worker's exception, with its message
            merged = part if merged is None else merge(merged, part)
            done += 1
            if progress:
                progress(done / len(futures), merged)
        return merged
    finally:
        if own:
            _close(client)


def render_frames(scenes: Sequence[T.Scene], address_or_client, **kwargs) -> list[RenderResult]:
    """One task per frame (a scene per frame, as the Blender exporter writes them)."""
    own = isinstance(address_or_client, str)
    client = client_for(address_or_client) if own else address_or_client
    try:
        futures = [client.submit(lambda s, kw: render_local(s, **kw), s, kwargs, pure=False) for s in scenes]
        return client.gather(futures)
    finally:
        if own:
            _close(client)


def _close(client) -> None:
    """Close a client made by client_for, and its LocalCluster if it started one."""
    cluster = getattr(client, "_tracer_cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()
