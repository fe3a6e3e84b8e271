"""`tracer render card` against the lecture's business-card program compiled from the seed."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

import tracer
from tracer.cli import card_ppm_bytes
from validation import card as C


@pytest.fixture(scope="module")
def seed_image(tmp_path_factory):
    if not shutil.which("g++"):
        pytest.skip("g++ is not installed (tools/install-system-deps.sh installs it)")
    exe = C.build_program(str(tmp_path_factory.mktemp("card")))
    return C.run_program(exe)


def test_transcription_fixes_each_match_once():
    with open(C.seed_path(), encoding="utf-8") as f:
        src = C.extract_program(f.read())
    assert "sqrt(*this%*this)" in src and "pow(l%r*(b>0),99)" in src and "(b*.2+.1)" in src
    assert src.count("(") == src.count(")")


def test_card_matches_seed_program_within_noise(seed_image):
    assert seed_image.shape == (512, 512, 3)
    r = tracer.render(tracer.builtin("card"), spp=64)
    stats = C.compare(seed_image, r.image, r.variance, r.samples)
    # per-pixel z-test at 4 sigma: a Gaussian passes 99.994 %; a 1 % brightness error ~92 %
    assert stats["fraction_within_4_sigma"] >= 0.999, stats
    assert stats["image_mean_relative_difference"] < 0.003, stats
    # and the comparison can fail: the same render 2 % too bright does
    worse = C.compare(seed_image, r.image * 1.02, r.variance, r.samples)
    assert worse["fraction_within_4_sigma"] < 0.99


def test_card_8bit_mapping_is_the_programs():
    img = np.array([[[0.0, 0.5, 1.2]]], np.float32)   # 1.2 -> 9 + 224*1.2 = 277.8 -> wraps to 21
    data = card_ppm_bytes(img, 64)
    header, px = data[:len(b"P6 1 1 255 ")], data[len(b"P6 1 1 255 "):]
    assert header == b"P6 1 1 255 "
    assert list(px) == [9, 121, 277 - 256]


def test_the_kept_program_is_the_lectures():
    """validation/seed/card_program.md (kept for a checkout without shared/) holds the lecture's
    program unchanged: extracted and fixed, it is the same source as from the lecture itself."""
    import os
    keep = os.path.join(os.path.dirname(C.__file__), "seed", "card_program.md")
    with open(keep, encoding="utf-8") as f:
        kept = C.extract_program(f.read())
    lecture = C.SEED_CANDIDATES[0]
    if not os.path.exists(lecture):
        pytest.skip("shared/seed is not beside this checkout")
    with open(lecture, encoding="utf-8") as f:
        assert kept == C.extract_program(f.read())
