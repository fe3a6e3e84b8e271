"""Cross-validation against Mitsuba 3: the quick validation run, the converter, and a wrong
scene that the statistical test must reject."""
from __future__ import annotations

import pytest

import tracer
from tracer.scene import types as T

mi = pytest.importorskip("mitsuba")
pytestmark = pytest.mark.mitsuba

from validation import run as V  # noqa: E402
from validation.compare import compare, z_test  # noqa: E402
from validation.mitsuba.convert import NotConvertible, to_mitsuba, variant  # noqa: E402


def test_quick_validation_run_passes(tmp_path, capsys):
    rc = V.run(quick=True, out_dir=str(tmp_path))
    out = capsys.readouterr().out
    assert rc == 0, out
    assert (tmp_path / "summary.json").exists() and (tmp_path / "report.md").exists()


def test_a_light_five_percent_too_bright_is_rejected():
    s = V.point_light_scene()
    wrong = V.point_light_scene()
    wrong.lights[0].intensity *= 1.05
    ok = compare(s, 48, 32, 128)
    # render ours with the wrong light against Mitsuba's reference of the right scene
    r = tracer.render(wrong, width=48, height=32, spp=128, integrator="path", sampler="independent", seed=7)
    from validation.compare import mitsuba_reference
    ref = mitsuba_reference(s, 48, 32, 128)
    res = z_test(r.image.astype(float), r.variance_of_mean, ref["mean"], ref["var_of_mean"], 128)
    assert ok["passed"] and not res["passed"], (ok["fraction_passing"], res["fraction_passing"])


def test_converter_states_everything_explicitly():
    d = to_mitsuba(tracer.builtin("materials"), spp=4, width=8, height=6)
    assert d["sensor"]["film"]["rfilter"] == {"type": "box"}
    assert d["sensor"]["film"]["component_format"] == "float32"
    assert d["sensor"]["sampler"]["type"] == "independent"
    assert d["sensor"]["fov_axis"] == "x"
    glass = [v for v in d.values() if isinstance(v, dict) and v.get("bsdf", {}).get("type") == "dielectric"]
    assert glass and glass[0]["bsdf"]["int_ior"] == 1.5 and glass[0]["bsdf"]["ext_ior"] == 1.0
    assert any(isinstance(v, dict) and v.get("bsdf", {}).get("type") == "twosided" for v in d.values())
    assert variant() in ("llvm_ad_rgb", "scalar_rgb")


def test_converter_refuses_what_it_cannot_represent():
    with pytest.raises(NotConvertible, match="rect lights"):
        to_mitsuba(tracer.builtin("cornell"), spp=1)
    c = tracer.builtin("cornell")
    c.lights = []
    with pytest.raises(NotConvertible, match=r"objects\[0\].material: phong"):
        to_mitsuba(c, spp=1)
    s = tracer.builtin("materials")
    s.background = T.SkyBackground()
    with pytest.raises(NotConvertible, match="background"):
        to_mitsuba(s, spp=1)


def test_cycles_agrees_with_us_where_its_shading_is_the_same():
    pytest.importorskip("bpy")
    from validation import cycles
    s = V.point_light_scene()
    ours = tracer.render(s, width=32, height=24, spp=128, sampler="independent").image
    img, seconds = cycles.render(cycles.build(s, 32, 24), 128)
    assert img.shape == ours.shape
    assert abs(img.mean() / ours.mean() - 1) < 0.02    # light units and camera convert exactly


def test_the_validation_runs_on_a_local_cluster(tmp_path, monkeypatch):
    """--cluster: comparisons are cluster tasks, and so is each Mitsuba reference run (a scene
    whose reference is not cached: here, into an empty cache); the numbers are the same
    functions of the same renders, so a right scene passes and a wrong one fails as locally."""
    pytest.importorskip("distributed")
    import numpy as np

    from tracer import cluster
    from validation import compare as C
    monkeypatch.setattr(V, "scenes", lambda quick: [(V.point_light_scene(), 48, 32, 128, "path")])
    monkeypatch.setenv("TRACER_VALIDATION_REFS", str(tmp_path / "refs"))   # workers see it too
    client = cluster.client_for("local:2")
    try:
        monkeypatch.setattr(cluster, "client_for", lambda address: client)
        monkeypatch.setattr(cluster, "close_client", lambda c: None)
        rc = V.run(quick=True, out_dir=str(tmp_path / "out"), cluster="local:2")
        ref = C.mitsuba_reference(V.point_light_scene(), 48, 32, 128, client=client, cache=False)
    finally:
        cl = client._tracer_cluster
        client.close()
        cl.close()
    assert rc == 0 and (tmp_path / "out" / "summary.json").exists()
    assert len(list((tmp_path / "refs").glob("*.npz"))) == 1     # the reference was made on the cluster, once
    local = C.mitsuba_reference(V.point_light_scene(), 48, 32, 128)   # from the cache the cluster run wrote
    assert np.array_equal(ref["mean"], local["mean"])          # same seeds on workers as here: same images


def test_whitted_matches_the_mitsuba_whitted_reference_and_not_mitsubas_path():
    """Our whitted against the Whitted integrator written for Mitsuba (delta lobes recurse,
    light sampling on the rest): it passes; against Mitsuba's full path tracer (indirect light
    included) it must fail, which shows the two references differ where it matters."""
    s = tracer.builtin("materials")
    s.render.max_depth = 6
    # 512 spp: the rough gold lit by the uniformly sampled sky is heavy-tailed (light sampling
    # only, no MIS, in both integrators), and at 128 spp a few pixels stray from the normal law
    ok = compare(s, 48, 27, 512, integrator="whitted")
    assert ok["passed"], ok["fraction_passing"]
    from validation.compare import mitsuba_reference, z_test
    path_ref = mitsuba_reference(s, 48, 27, 512)
    ours, var = ok["raw"]["ours"], ok["raw"]["var_ours"]
    assert not z_test(ours.astype(float), var, path_ref["mean"], path_ref["var_of_mean"], 512)["passed"]
