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
