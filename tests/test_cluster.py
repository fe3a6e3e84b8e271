"""Rendering on a Dask LocalCluster (loopback only, in the test process)."""
from __future__ import annotations

import os

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

import tracer  # noqa: E402
from tracer import cluster  # noqa: E402
from tracer.scene import types as T  # noqa: E402


@pytest.fixture(scope="module")
def client():
    c = cluster.client_for("local:2")
    yield c
    cl = c._tracer_cluster
    c.close()
    cl.close()


def test_two_worker_render_equals_the_single_process_render(client):
    s = tracer.builtin("cornell")
    kw = dict(width=48, height=40, spp=12, seed=3)
    seen = []
    r = cluster.render(s, client, passes=4, progress=lambda f, m: seen.append((f, m.samples)), **kw)
    ref = tracer.render(s, **kw)
    assert r.samples == 12 and r.sample_range == (0, 12)
    assert np.allclose(r.image, ref.image, rtol=1e-5, atol=1e-7)   # equal up to float summation order
    assert np.allclose(r.m2, ref.m2, rtol=1e-4, atol=1e-7)
    assert [f for f, _ in seen] == [0.25, 0.5, 0.75, 1.0] and seen[-1][1] == 12


def test_frames_render_once_each(client):
    scenes = []
    for i in range(3):
        s = tracer.builtin("point")
        s.lights[0].position = (2.0 + i, -2.5, 4.0)
        scenes.append(s)
    out = cluster.render_frames(scenes, client, width=24, height=16, spp=2)
    assert len(out) == 3
    for s, r in zip(scenes, out):
        assert np.array_equal(r.image, tracer.render(s, width=24, height=16, spp=2).image)


def test_a_scene_that_fails_on_a_worker_stops_with_its_message(client):
    bad = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.PhongMaterial())])
    with pytest.raises(ValueError, match="physically based material"):
        cluster.render(bad, client, passes=2, integrator="path", width=8, height=8, spp=2)


def test_a_worker_killed_mid_render_still_gives_the_complete_image(client):
    s = tracer.builtin("cornell")
    kw = dict(width=96, height=72, spp=32, seed=1)   # passes long enough to be in flight at the kill
    import signal
    pids = client.run(os.getpid)            # worker address -> process id
    killed = []

    def progress(f, merged):
        if not killed:
            # one worker process dies abruptly: its nanny restarts it and Dask reruns its tasks
            pid = sorted(pids.values())[0]
            killed.append(pid)
            os.kill(pid, signal.SIGKILL)
    r = cluster.render(s, client, passes=8, progress=progress, **kw)
    ref = tracer.render(s, **kw)
    assert killed and r.samples == 32
    assert np.allclose(r.image, ref.image, rtol=1e-5, atol=1e-7)


def test_cli_renders_on_a_local_cluster(tmp_path):
    import subprocess
    import sys
    out = tmp_path / "c.exr"
    p = subprocess.run([sys.executable, "-m", "tracer", "render", "card", "--size", "32x32", "--spp", "4",
                        "--cluster", "local:1", "--passes", "2", "-o", str(out), "-q"],
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    img = tracer.read_image(str(out), "linear")
    assert np.allclose(img, tracer.render(tracer.builtin("card"), width=32, height=32, spp=4).image, rtol=1e-5, atol=1e-6)


def test_tiles_give_the_single_process_image_bit_for_bit(client):
    s = tracer.builtin("cornell")
    kw = dict(width=50, height=37, spp=4, seed=3, aovs=["depth", "normal"])
    ref = tracer.render(s, **kw)
    r = cluster.render(s, client, passes=1, tiles=6, **kw)
    assert r.region is None and r.image.shape == ref.image.shape and r.samples == 4
    assert np.array_equal(r.image, ref.image) and np.array_equal(r.m2, ref.m2)
    assert all(np.array_equal(r.aovs[k], ref.aovs[k]) for k in ref.aovs)


def test_tiles_and_passes_merge_progressively(client):
    s = tracer.builtin("cornell")
    kw = dict(width=40, height=30, spp=8, seed=5)
    seen = []
    r = cluster.render(s, client, passes=2, tiles=3, progress=lambda f, m: seen.append((f, m.samples)), **kw)
    ref = tracer.render(s, **kw)
    assert np.allclose(r.image, ref.image, rtol=1e-5, atol=1e-7)
    # six tasks; the image reports samples only once every tile has some, and ends complete
    assert len(seen) == 6 and seen[-1] == (1.0, 8) and all(n in (0, 4, 8) for _, n in seen)


def test_merging_is_order_independent():
    s = tracer.builtin("cornell")
    c = tracer.compile_scene(s)
    parts = [tracer.render(c, width=24, height=16, spp=9, sample_range=r) for r in ((0, 2), (2, 5), (5, 9))]
    a = tracer.merge(tracer.merge(parts[0], parts[1]), parts[2])
    b = tracer.merge(parts[2], tracer.merge(parts[1], parts[0]))
    assert a.sample_range == b.sample_range == (0, 9)
    assert np.allclose(a.image, b.image, rtol=1e-6, atol=1e-7) and np.allclose(a.m2, b.m2, rtol=1e-5, atol=1e-7)


def test_split_tiles_covers_the_image_once():
    for w, h, n in ((50, 37, 6), (10, 3, 7), (1, 1, 4), (640, 480, 12)):
        cover = np.zeros((h, w), int)
        for x0, y0, x1, y1 in cluster.split_tiles(w, h, n):
            assert x1 > x0 and y1 > y0
            cover[y0:y1, x0:x1] += 1
        assert (cover == 1).all()


def test_cancel_stops_the_cluster_render(client):
    s = tracer.builtin("cornell")
    calls = []
    r = cluster.render(s, client, passes=16, width=96, height=72, spp=64,
                       cancel=lambda: calls.append(1) or len(calls) > 1)
    assert r.cancelled and r.samples < 64


def test_cli_frames_render_every_frame_once(tmp_path, client):
    import subprocess
    import sys
    for i in (1, 2, 3):
        s = tracer.builtin("point")
        s.lights[0].position = (2.0 + i, -2.5, 4.0)
        tracer.save_scene(s, str(tmp_path / f"shot_{i:04d}.json"))
    addr = client.scheduler.address
    p = subprocess.run([sys.executable, "-m", "tracer", "render", str(tmp_path / "shot_####.json"), "--frames", "1..3",
                        "--size", "24x16", "--spp", "2", "--cluster", addr, "-o", str(tmp_path / "f.exr"), "-q"],
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    for i in (1, 2, 3):
        img = tracer.read_image(str(tmp_path / f"f_{i:04d}.exr"), "linear")
        ref = tracer.render(tracer.load_scene(str(tmp_path / f"shot_{i:04d}.json")), width=24, height=16, spp=2)
        assert np.array_equal(img, ref.image)
    assert not (tmp_path / "f_0004.exr").exists()
    p = subprocess.run([sys.executable, "-m", "tracer", "render", str(tmp_path / "shot_####.json"), "--frames", "1..4",
                        "-q"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "shot_0004.json: file not found" in p.stderr


def test_the_cluster_model_is_consistent():
    """validation bench cluster's model: one machine is the plain time, tiles scale with the
    machines while full-image passes saturate the client."""
    from validation.bench_cluster import NETWORK_BYTES_PER_S, model
    m = {"seconds_per_pixel_sample": 3e-7, "merge_s_per_megapixel": 0.04,
         "rows": [{"workers": 1, "tasks": 8, "overhead_per_task_ms": 20.0}]}
    out = model(m, machines=(1, 4, 64))
    tiles = {r["machines"]: r for r in out["still"] if r["split"] == "tiles"}
    passes = {r["machines"]: r for r in out["still"] if r["split"] == "passes"}
    assert abs(tiles[1]["speedup"] - 1) < 1e-3 and abs(passes[1]["speedup"] - 1) < 1e-2
    assert tiles[64]["speedup"] > 60 and passes[64]["speedup"] < tiles[64]["speedup"]
    # a full-image pass result is 24 bytes a pixel; 256 of them through the client
    assert passes[64]["client_s"] > 256 * 3840 * 2160 * 24 / NETWORK_BYTES_PER_S
    frames = {r["machines"]: r["speedup"] for r in out["animation"]}
    assert abs(frames[1] - 1) < 1e-3 and 4 * 0.95 < frames[4] <= 4
