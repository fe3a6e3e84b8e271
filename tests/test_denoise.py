"""Denoising (tracer/denoise.py): Intel Open Image Denoise guided by the first hit's albedo and
normal, prefiltered; through the API and the CLI (the Blender engine's F12 in test_addon.py)."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import tracer

pytest.importorskip("pyoidn")
from tracer.denoise import AOVS, denoise, denoise_image  # noqa: E402

PY = sys.executable


def relmse(a, ref):
    return float(np.mean((a - ref) ** 2 / (ref ** 2 + 1e-2)))


@pytest.fixture(scope="module")
def cornell():
    s = tracer.builtin("cornell-pbr")
    ref = tracer.render(s, width=96, height=96, spp=512, seed=9).image
    return s, ref


def test_denoising_brings_a_4_spp_render_near_the_converged_one(cornell):
    """The Cornell box at 4 spp: denoised, its relMSE against a 512-spp render is under a fifth
    of the noisy one's (measured: a seventeenth), the guided denoise beats the colour alone, and
    the noisy image is kept beside the denoised one."""
    s, ref = cornell
    r = tracer.render(s, width=96, height=96, spp=4, aovs=AOVS)
    d = denoise(r)
    assert d.image.shape == r.image.shape and np.isfinite(d.image).all()
    assert relmse(d.image, ref) < 0.2 * relmse(r.image, ref)
    assert relmse(d.image, ref) < relmse(denoise_image(r.image), ref)
    assert d.aovs["noisy"] is r.image and r.aovs.keys() <= d.aovs.keys()
    # a clean image stays what it is: denoising the converged render changes it by under 1 %
    clean = tracer.render(s, width=96, height=96, spp=512, seed=9, aovs=AOVS)
    assert relmse(denoise(clean).image, clean.image) < 1e-3


def test_bad_denoiser_input_is_a_clear_error():
    img = np.zeros((4, 4, 3), np.float32)
    with pytest.raises(ValueError, match="together"):
        denoise_image(img, albedo=img)
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        denoise_image(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="quality"):
        denoise_image(img, quality="best")
    with pytest.raises(ValueError, match="albedo image"):
        denoise_image(img, albedo=np.zeros((2, 2, 3)), normal=np.zeros((2, 2, 3)))


def test_the_cli_denoises_when_asked_or_when_the_scene_says(tmp_path, cornell):
    """--denoise (or the scene's render.denoise) writes the denoised image; the albedo and normal
    it read are not written unless asked for; --no-denoise overrides the scene."""
    _, ref = cornell

    def run(*args):
        p = subprocess.run([PY, "-m", "tracer", "render", *args], capture_output=True, text=True, cwd=tmp_path,
                           timeout=300)
        assert p.returncode == 0, p.stderr
        return p
    run("cornell-pbr", "--size", "96x96", "--spp", "4", "-o", "noisy.exr")
    p = run("cornell-pbr", "--size", "96x96", "--spp", "4", "-o", "clean.exr", "--denoise", "--aov", "depth")
    assert "denoised" in p.stdout
    noisy, clean = (tracer.read_image(str(tmp_path / f), "linear") for f in ("noisy.exr", "clean.exr"))
    assert relmse(clean, ref) < 0.2 * relmse(noisy, ref)
    assert os.path.exists(tmp_path / "clean.depth.exr")
    assert not os.path.exists(tmp_path / "clean.albedo.exr") and not os.path.exists(tmp_path / "clean.normal.exr")
    s = tracer.builtin("cornell-pbr")
    s.render.denoise = True
    tracer.save_scene(s, str(tmp_path / "s.json"))
    run("s.json", "--size", "96x96", "--spp", "4", "-o", "scene.exr")
    run("s.json", "--size", "96x96", "--spp", "4", "-o", "off.exr", "--no-denoise")
    assert np.allclose(tracer.read_image(str(tmp_path / "scene.exr"), "linear"), clean, atol=1e-4)
    assert np.allclose(tracer.read_image(str(tmp_path / "off.exr"), "linear"), noisy, atol=1e-6)
