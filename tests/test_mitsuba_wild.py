"""The wild-scene corpus (validation/mitsuba/wild/): every scene published by others or written in
users' habits loads unmodified or is refused in one line naming the file, the line and the plugin;
the corpus run's z-test is calibrated and can fail; two scenes pass it against Mitsuba quickly."""
from __future__ import annotations

import os

import numpy as np
import pytest

from tracer.scene import SceneError
from tracer.scene.mitsuba_xml import load_mitsuba
from validation import mitsuba_wild as W

SCENES = W.corpus_scenes()
NAMES = [name for name, _ in SCENES]


def test_the_corpus_has_its_sources_and_their_licences():
    folders = {n.split(os.sep)[0] for n in NAMES}
    assert {"mitsuba-blender", "generated"} <= folders
    for f in folders:
        with open(os.path.join(W.CORPUS, f, "SOURCE.md")) as fh:
            assert "icence" in fh.read()
    assert os.path.exists(os.path.join(W.CORPUS, "mitsuba-blender", "LICENSE"))


@pytest.mark.parametrize("name", NAMES)
def test_a_corpus_scene_loads_or_is_refused_in_one_line(name):
    """A scene Mitsuba can render (it has a sensor) loads; the others are refused in one line that
    names the file (and, for a plugin, its line)."""
    path = os.path.join(W.CORPUS, name)
    with open(path) as f:
        has_sensor = "<sensor" in f.read()
    try:
        load_mitsuba(path)
    except SceneError as e:
        msg = str(e)
        assert "\n" not in msg and os.path.basename(path) in msg
        if has_sensor:   # what we refuse where Mitsuba renders: the two Mitsuba 3 also refuses
            assert any(k in msg for k in ("nested <rfilter", "has no property 'high_quality_edges'")), msg
        else:
            assert "no <sensor>" in msg


def test_the_welch_test_passes_the_same_renderer_and_fails_a_wrong_patch():
    """Two renderers of one image pass (over 20 draws, none fails); a patch of 1 % of the pixels 30 %
    too bright (12 standard errors) fails.  A global bias of a percent is the mean ratio's to show, with
    its standard error, not the per-pixel test's."""
    rng = np.random.default_rng(4)
    mean = rng.uniform(0.2, 1.0, (32, 32, 3))
    draw = lambda m: m + rng.normal(0, 0.05, (8, *m.shape)) * m
    assert min(W.welch_pass_fraction(draw(mean), draw(mean)) for _ in range(20)) >= W.PASS_FRACTION
    bad = mean.copy()
    bad[:3, :4] *= 1.3
    assert W.welch_pass_fraction(draw(mean), draw(bad)) < W.PASS_FRACTION


@pytest.mark.parametrize("name", ["generated/roughplastic_floor.xml", "generated/thin_pane_and_null.xml"])
def test_two_generated_scenes_pass_against_mitsuba(name):
    pytest.importorskip("mitsuba")
    row = W.run_scene(os.path.join(W.CORPUS, name), budget=1 << 19, runs=6)
    assert row["status"] == "pass", row
    assert abs(row["mean_ratio"] - 1) < 4 * row["mean_ratio_se"] + 2e-3, row
