"""The `tracer` command: render, scenes, info, bad input, Ctrl-C."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

import tracer

PY = sys.executable


def run(*args, cwd=None, timeout=120):
    return subprocess.run([PY, "-m", "tracer", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def test_render_builtin_writes_exr_png_and_aovs(tmp_path):
    out = tmp_path / "card.exr"
    p = run("render", "card", "-o", str(out), "--size", "32x24", "--spp", "2", "--aov", "depth,normal", "--quiet")
    assert p.returncode == 0, p.stderr
    assert "wrote" in p.stdout and p.stderr == ""
    img = tracer.read_image(str(out), "linear")
    assert img.shape == (24, 32, 3) and img.max() > 0
    assert (tmp_path / "card.depth.exr").exists() and (tmp_path / "card.normal.exr").exists()
    import OpenImageIO as oiio
    spec = oiio.ImageInput.open(str(out)).spec()
    assert spec.get_int_attribute("tracer:spp") == 2
    assert spec.get_string_attribute("tracer:integrator") == "whitted"
    assert len(spec.get_string_attribute("tracer:scene_hash")) == 16


def test_default_outputs_and_progress(tmp_path):
    p = run("render", "point", "--size", "40x30", "--spp", "4", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "renders" / "point.exr").exists() and (tmp_path / "renders" / "point.png").exists()
    assert "100.0%" in p.stderr and "4.80k/4.80k samples" in p.stderr and "samples/s" in p.stderr  # 40x30x4


def test_card_ppm_option(tmp_path):
    p = run("render", "card", "-o", str(tmp_path / "c.png"), "--size", "16x16", "--spp", "4", "--quiet",
            "--card-ppm", str(tmp_path / "c.ppm"))
    assert p.returncode == 0, p.stderr
    data = (tmp_path / "c.ppm").read_bytes()
    assert data.startswith(b"P6 16 16 255 ") and len(data) == len(b"P6 16 16 255 ") + 16 * 16 * 3


def test_scenes_lists_builtins():
    p = run("scenes")
    assert p.returncode == 0
    for name in ("card", "cornell", "knot", "point", "spot", "directional", "rect", "sphere", "envmap"):
        assert name in p.stdout


def test_info_reports_features():
    p = run("info", "card")
    assert p.returncode == 0, p.stderr
    for word in ("soft shadows", "depth of field", "reflection", "checker", "51 (", "sky",
                 "50 bounded objects under a top-level BVH", "1 unbounded"):
        assert word in p.stdout, word
    p = run("info", "cornell-pbr")
    assert "8 mesh objects (32 triangles) flattened into one world-space BVH" in p.stdout, p.stdout


@pytest.mark.parametrize("args,expect", [
    (["render", "nosuchscene"], "no built-in scene named 'nosuchscene'"),
    (["render", "missing.json"], "missing.json: file not found"),
    (["render", "card", "--integrator", "path", "--size", "4x4"], "the path integrator needs a physically based material"),
    (["render", "card", "--aov", "bogus"], "unknown AOV 'bogus'"),
    (["render", "card", "-o", "x.bmp2"], "unsupported output extension"),
    (["render", "card", "--spp", "0"], "spp must be"),
])
def test_bad_input_is_a_clean_error(tmp_path, args, expect):
    p = run(*args, cwd=tmp_path)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert expect in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_bad_scene_file_names_file_and_field(tmp_path):
    f = tmp_path / "s.json"
    f.write_text('{"format": "tracer-scene", "version": 1, "objects": [{"shape": {"type": "sphere", "radius": -1}}]}')
    p = run("render", str(f))
    assert p.returncode == 2
    assert f"{f}: objects[0].shape.radius: must be > 0, got -1" in p.stderr


def test_size_flag_is_validated():
    p = run("render", "card", "--size", "big")
    assert p.returncode == 2 and "expected WxH" in p.stderr


def test_ctrl_c_stops_cleanly_and_writes_nothing(tmp_path):
    out = tmp_path / "big.exr"
    proc = subprocess.Popen([PY, "-m", "tracer", "render", "cornell", "--size", "1024x1024", "--spp", "512",
                             "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=20)
    assert time.perf_counter() - t0 < 5
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert not out.exists() and not [f for f in os.listdir(tmp_path) if f.startswith(".tmp")]


def test_info_prints_the_plan():
    """`tracer info` says what a render uses and what it skips, from the scene's contents."""
    p = run("info", "cornell-pbr")
    uses = next(l for l in p.stdout.splitlines() if l.startswith("uses"))
    skips = next(l for l in p.stdout.splitlines() if l.startswith("skips"))
    assert "shadow rays" in uses and "world-space mesh BVH" in uses, uses
    for word in ("refraction rays (no transmissive material)", "ray marching (no implicit", "top-level BVH",
                 "depth of field (pinhole camera)"):
        assert word in skips, (word, skips)
    p = run("info", "sdf_gallery")
    uses = next(l for l in p.stdout.splitlines() if l.startswith("uses"))
    assert "ray marching (24 sdf)" in uses, uses


def test_plan_follows_the_scene():
    import tracer
    from tracer.plan import plan
    from tracer.scene import types as T
    dark = T.Scene(name="dark", camera=T.PerspectiveCamera(position=(0, -3, 0), look_at=(0, 0, 0), fov=40),
                   objects=[T.Object(shape=T.Sphere(center=(0, 0, 0), radius=1), material=T.DiffuseMaterial())],
                   render=T.RenderSettings(integrator="path", max_depth=4, rr_depth=5))
    steps = {s.name: s for s in plan(tracer.compile_scene(dark))}
    assert not steps["shadow rays"].used and steps["shadow rays"].why == "no lights or emitters"
    assert not steps["Russian roulette"].used and not steps["top-level BVH"].used
    dark.lights = [T.PointLight(position=(0, -2, 2), intensity=1.0)]
    dark.render.rr_depth = 2
    steps = {s.name: s for s in plan(tracer.compile_scene(dark))}
    assert steps["shadow rays"].used and steps["Russian roulette"].used
    card = {s.name: s for s in plan(tracer.compile_scene(tracer.builtin("card")))}
    assert card["soft shadows"].used and card["depth of field"].used and card["reflection rays"].used
    assert not card["refraction rays"].used


def test_an_emitter_of_zero_area_is_an_error_naming_the_file_and_the_object(tmp_path):
    """Found by the Mitsuba importer's fuzzer: a sphere emitter of radius 5e-324 loads (a positive
    radius) but its area underflows to 0; the build's error named neither the file nor the object."""
    xml = tmp_path / "tiny.xml"
    xml.write_text("""<scene version="3.0.0">
    <integrator type="path"/>
    <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
    <shape type="sphere"><float name="radius" value="1"/><point name="center" x="0" y="0" z="5"/></shape>
    <shape type="sphere"><float name="radius" value="5e-324"/><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
</scene>
""")
    r = subprocess.run([sys.executable, "-m", "tracer", "render", str(xml), "-o", str(tmp_path / "o.exr"), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == (f"tracer: error: {xml}: objects[1].emitter: the shape has zero area (a zero scale or "
                                "collapsed triangles), so it cannot emit")
