"""Mitsuba 3 XML import and Mitsuba's own render tests (a first slice)."""
from __future__ import annotations

import os

import numpy as np
import pytest

import tracer
from tracer.scene import SceneError
from tracer.scene.mitsuba_xml import load_mitsuba
from validation import mitsuba_suite as M

SUITE = M.suite_dir()
needs_suite = pytest.mark.skipif(SUITE is None, reason="shared/mitsuba-tests is not beside this checkout")


@needs_suite
def test_floating_sphere_passes_mitsubas_own_reference():
    res = M.run_scene(os.path.join(SUITE, "floating_sphere", "test_directional_direct.xml"))
    assert res["status"] == "pass", res.get("fraction_passing")
    # and the test has power: 3 % too bright fails it (as Mitsuba's does)
    from scipy import stats
    ref, var = res["ref"], tracer.read_image(
        os.path.join(SUITE, "floating_sphere", "refs", "test_directional_ref_rgb_var.exr"), "linear")
    z = np.abs(res["image"] * 1.03 - ref) * np.sqrt(res["spp"] / np.maximum(var, 1e-4))
    alpha = 1 - 0.99 ** (1 / (ref.shape[0] * ref.shape[1]))
    assert np.mean(2 * stats.norm.sf(z) > alpha) < 0.9975


@needs_suite
def test_unsupported_plugins_are_named_with_file_and_line():
    xml = os.path.join(SUITE, "spot_light", "test_spot_direct.xml")
    with pytest.raises(SceneError, match=r"test_spot_direct.xml: line 13: nested <texture type=\"bitmap\">"):
        load_mitsuba(xml)
    res = M.run_scene(os.path.join(SUITE, "orthographic_sensor", "test_orthographic_path.xml"))
    assert res["status"] == "unsupported" and "checkerboard" in res["reason"]


def test_xml_errors(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<scene><shape type='sphere'>")
    with pytest.raises(SceneError, match="invalid XML"):
        load_mitsuba(str(bad))
    with pytest.raises(SceneError, match="file not found"):
        load_mitsuba(str(tmp_path / "none.xml"))
    undefined = tmp_path / "u.xml"
    undefined.write_text('<scene version="3.0.0">\n  <sensor type="perspective">\n'
                         '    <float name="fov" value="$fov"/>\n  </sensor>\n</scene>\n')
    with pytest.raises(SceneError, match=r"u.xml: line 3: \$fov is not defined"):
        load_mitsuba(str(undefined))
    odd = tmp_path / "o.xml"
    odd.write_text('<scene version="3.0.0">\n<sensor type="perspective"/>\n<shape type="cylinder"/>\n</scene>\n')
    with pytest.raises(SceneError, match=r"line 3: unsupported shape plugin 'cylinder'"):
        tracer.load_scene(str(odd))


def test_a_simple_xml_scene_loads_and_renders(tmp_path):
    xml = tmp_path / "s.xml"
    xml.write_text("""<scene version="3.0.0">
  <default name="spp" value="4"/>
  <integrator type="path"><integer name="max_depth" value="3"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,-4,1" target="0,0,0" up="0,0,1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="12"/><rfilter type="box"/></film>
  </sensor>
  <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></bsdf>
  <shape type="sphere"><float name="radius" value="1"/><ref id="white"/></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="5"/><translate z="-1"/></transform><ref id="white"/></shape>
  <emitter type="point"><point name="position" x="2" y="-2" z="3"/><rgb name="intensity" value="10"/></emitter>
</scene>
""")
    s = tracer.load_scene(str(xml))
    assert s.render.spp == 4 and s.render.max_depth == 3 and s.camera.fov == 40
    assert s.objects[0].material.two_sided and s.lights[0].position == (2.0, -2.0, 3.0)
    r = tracer.render(s)
    assert r.image.shape == (12, 16, 3) and np.isfinite(r.image).all() and r.image.mean() > 0


def test_cli_renders_xml_with_defines(tmp_path):
    import subprocess
    import sys
    xml = tmp_path / "d.xml"
    xml.write_text("""<scene version="3.0.0">
  <default name="spp" value="64"/>
  <default name="res" value="8"/>
  <sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,-4,0" target="0,0,0" up="0,0,1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
    <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
  </sensor>
  <shape type="sphere"><bsdf type="diffuse"/></shape>
  <emitter type="constant"/>
</scene>
""")
    out = tmp_path / "d.exr"
    p = subprocess.run([sys.executable, "-m", "tracer", "render", str(xml), "-D", "spp=3", "-D", "res=6", "-o", str(out), "-q"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    import OpenImageIO as oiio
    spec = oiio.ImageInput.open(str(out)).spec()
    assert (spec.width, spec.height, spec.get_int_attribute("tracer:spp")) == (6, 6, 3)
    gauss = tmp_path / "g.xml"
    gauss.write_text(xml.read_text().replace('<rfilter type="box"/>', ""))
    g = subprocess.run([sys.executable, "-m", "tracer", "render", str(gauss)], capture_output=True, text=True)
    assert g.returncode == 2 and "Mitsuba's default is a Gaussian" in g.stderr
    bad = subprocess.run([sys.executable, "-m", "tracer", "render", "card", "-D", "x=1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "-D applies to Mitsuba XML scenes only" in bad.stderr
