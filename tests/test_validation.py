"""Cross-validation against Mitsuba 3: the quick validation run, the converter, and a wrong
scene that the statistical test must reject."""
from __future__ import annotations

import numpy as np
import pytest

import tracer
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G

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


def _smooth_scene(film="splat"):
    """A diffuse floor lit by a sphere emitter the camera does not see, under a grey sky: no
    edges, so every pixel's noise is what its variance estimate describes."""
    return T.Scene(objects=[T.Object(shape=T.Plane(), material=T.DiffuseMaterial(reflectance=(0.6, 0.5, 0.4))),
                            T.Object(shape=T.Sphere(center=(1.5, 0.5, 0.8), radius=0.3), camera_visible=False,
                                     material=T.DiffuseMaterial(reflectance=(0, 0, 0)),
                                     emitter=T.AreaEmitter(radiance=(20.0, 20.0, 20.0)))],
                   camera=T.PerspectiveCamera(position=(0, 0, 3), look_at=(0, 0, 0), up=(0, 1, 0), fov=40.0),
                   background=T.ConstantBackground(color=(0.3, 0.3, 0.3)),
                   render=T.RenderSettings(width=40, height=30, integrator="path", max_depth=3, sampler="independent",
                                           pixel_filter="gaussian", film=film))


@pytest.mark.parametrize("film", ["splat", "importance"])
def test_the_z_test_is_calibrated_and_has_power(film):
    """The validation's z-test (compare.z_test) between two renders of one renderer with
    different seeds: its per-pixel-channel p-values are uniform (5 % below 0.05, 1 % below
    0.01, within binomial noise and the estimated variances' own), so it passes; with one image
    3 % too bright it fails, and a 1 % error moves the image's mean z by more than 10 standard
    errors (of independent pixels: splatted neighbours share samples, which widens the mean z's
    spread without the error, so that bound is checked on the importance-sampled film only)."""
    from scipy import stats
    c = tracer.compile_scene(_smooth_scene(film))
    spp = 64
    a, b = tracer.render(c, spp=spp, seed=1), tracer.render(c, spp=spp, seed=2)
    same = z_test(a.image, a.variance_of_mean, b.image, b.variance_of_mean, spp)
    assert same["passed"], same
    sigma = np.sqrt(a.variance_of_mean + b.variance_of_mean)
    p = 2 * stats.norm.sf(np.abs((a.image - b.image) / sigma))
    n = p.size
    for level in (0.05, 0.01):
        lo, hi = stats.binom.ppf([0.0005, 0.9995], n, level) / n
        assert lo * 0.8 <= float(np.mean(p < level)) <= hi * 1.25, (level, float(np.mean(p < level)))
    bright = z_test(a.image * 1.03, a.variance_of_mean * 1.03 ** 2, b.image, b.variance_of_mean, spp)
    assert not bright["passed"], bright
    z1 = (a.image * 1.01 - b.image) / sigma
    assert float(z1.mean()) * np.sqrt(n) > 10.0, float(z1.mean())
    if film == "importance":    # independent pixels: without the error the mean z is N(0, 1 / n)
        assert abs(float(((a.image - b.image) / sigma).mean())) * np.sqrt(n) < 4.0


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
    # a normal map framed by Blender's vertex tangents: Mitsuba frames it by dp/du
    quad = G.quads([[(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]])
    quad.uvs = ((quad.positions[:, :2] + 1) / 2).astype(np.float32)
    quad.attributes["vertex_tangent"] = np.tile(np.float32([0, 1, 0, 1]), (4, 1))
    nm = T.NormalMapMaterial(normal_map=T.ImageTexture(pixels=np.full((1, 1, 3), 0.5, np.float32), colorspace="linear"),
                             material=T.DiffuseMaterial())
    s = T.Scene(objects=[T.Object(shape=T.Mesh(data=quad), material=nm)], lights=[T.PointLight()])
    with pytest.raises(NotConvertible, match="vertex tangents"):
        to_mitsuba(s, spp=1)
    quad.attributes.pop("vertex_tangent")
    assert to_mitsuba(s, spp=1)
    # objects hidden from the camera: all the emitters and nothing else is Mitsuba's hide_emitters
    lamp = T.Object(shape=T.Sphere(center=(0, 0, 2), radius=0.2), material=T.DiffuseMaterial(),
                    emitter=T.AreaEmitter(radiance=(1, 1, 1)), camera_visible=False)
    s.objects.append(lamp)
    assert to_mitsuba(s, spp=1)["integrator"]["hide_emitters"] is True
    s.objects[0].camera_visible = False
    with pytest.raises(NotConvertible, match="camera_visible"):
        to_mitsuba(s, spp=1)
    s.objects[0].camera_visible = True
    lamp.emitter.transparent = True          # a Blender light: Mitsuba's emitters always block light
    with pytest.raises(NotConvertible, match="transparent"):
        to_mitsuba(s, spp=1)
    lamp.emitter.transparent = False
    s.lights = [T.SpotLight(edge="cycles", blend=0.3)]       # Blender's smoothstep edge
    with pytest.raises(NotConvertible, match="edge"):
        to_mitsuba(s, spp=1)
    s.lights = [T.DirectionalLight(angle=2.0)]                # Blender's sun disk
    with pytest.raises(NotConvertible, match="angle"):
        to_mitsuba(s, spp=1)


def test_cycles_agrees_with_us_where_its_shading_is_the_same():
    pytest.importorskip("bpy")
    from validation import cycles
    s = V.point_light_scene()
    ours = tracer.render(s, width=32, height=24, spp=128, sampler="independent").image
    img, seconds = cycles.render(cycles.build(s, 32, 24), 128)
    assert img.shape == ours.shape
    assert abs(img.mean() / ours.mean() - 1) < 0.02    # light units and camera convert exactly


def test_cycles_renders_the_cornell_box_as_we_do():
    """The Cornell box in Cycles: diffuse walls and a one-sided area light (Cycles' two-sided
    emission switched off behind by the Backfacing output): the means agree to 2 % and every
    6 x 6 block to 5 % (the blocks' noise at 1024 samples is a few percent; a two-sided light
    stays inside that too, so this checks units and geometry, not the light's back)."""
    pytest.importorskip("bpy")
    from validation import cycles
    s = tracer.builtin("cornell-pbr")
    ours = tracer.render(s, width=24, height=24, spp=1024, sampler="independent").image.astype(float)
    img, _ = cycles.render(cycles.build(s, 24, 24), 1024)
    blocks = lambda a: a.reshape(4, 6, 4, 6, 3).mean((1, 3))
    assert np.abs(blocks(img) / np.maximum(blocks(ours), 1e-3) - 1).max() < 0.05
    assert abs(img.mean() / ours.mean() - 1) < 0.02


def test_cycles_renders_mirror_glass_and_rough_gold_as_we_do():
    """The materials scene (diffuse, mirror, smooth glass and GGX rough gold under a sun and a sky)
    in Cycles with its Filter Glossy off: its Glossy, Glass and Metallic (physical conductor) BSDFs
    give our image, so the benchmarks judge Cycles against Mitsuba's reference there.  With Filter
    Glossy on (Cycles' default) the gold is visibly darker: the block test fails, as it must."""
    pytest.importorskip("bpy")
    from validation import cycles
    s = tracer.builtin("materials")
    s.render.max_depth = 6
    w, h = 48, 24
    ours = tracer.render(s, width=w, height=h, spp=1024, sampler="independent").image.astype(float)
    sc = cycles.build(s, w, h)
    img, _ = cycles.render(sc, 1024)
    blocks = lambda a: a.reshape(4, 6, 8, 6, 3).mean((1, 3))
    assert abs(img.mean() / ours.mean() - 1) < 0.01
    assert np.abs(blocks(img) / np.maximum(blocks(ours), 1e-2) - 1).max() < 0.06
    sc.cycles.blur_glossy = 1.0
    blurred, _ = cycles.render(sc, 1024)
    assert np.abs(blocks(blurred) / np.maximum(blocks(ours), 1e-2) - 1).max() > 0.06


def test_cycles_sees_the_image_environment_as_we_do():
    """The benchmarks' Cycles scene of an image environment (validation/cycles.py resamples it
    into Blender's layout, undoing Mitsuba's layout and the map's rotation): the rows that see
    only the sky agree with ours to 1 %, and a map turned by 90 degrees (a wrong frame) does not."""
    pytest.importorskip("bpy")
    import copy
    from validation import cycles
    s = V.envmap_scene()
    ours = tracer.render(s, width=48, height=32, spp=64, sampler="independent").image
    img, _ = cycles.render(cycles.build(s, 48, 32), 64)
    sky = np.s_[:5]
    assert abs(img[sky].mean() / ours[sky].mean() - 1) < 0.01
    assert np.abs(img[sky].mean((0, 2)) / ours[sky].mean((0, 2)) - 1).max() < 0.03   # column by column
    turned = copy.deepcopy(s)
    turned.background.rotation = 90.0
    wrong, _ = cycles.render(cycles.build(turned, 48, 32), 64)
    assert np.abs(wrong[sky].mean((0, 2)) / ours[sky].mean((0, 2)) - 1).max() > 0.05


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


def _seed_mean(sc, spp: int, runs: int = 8):
    """A loaded Mitsuba scene rendered with seeds 0..runs-1: the mean image and the variance of
    that mean from the seeds' spread."""
    imgs = [np.array(mi.render(sc, seed=s, spp=spp), np.float64)[..., :3] for s in range(runs)]
    return np.mean(imgs, 0), np.var(imgs, 0, ddof=1) / runs


def test_converter_inverts_the_importers_conventions(tmp_path):
    """XML -> our importer -> our converter -> Mitsuba renders what Mitsuba renders from the
    XML itself: uv flips, to_uv on bitmaps and
    checkerboards, the swapped parity of a scalar checkerboard, anisotropic roughness, a
    textured PLY area light, a Gaussian filter.  Needs no shared/ data."""
    import mitsuba as mi
    from tracer.scene.mitsuba_xml import load_mitsuba
    variant()
    rng = np.random.default_rng(3)
    tracer.write_image(str(tmp_path / "tex.png"), rng.random((5, 7, 3)).astype(np.float32))
    from tracer.scene.ply import write_ply
    # a PLY (Mitsuba reads its uv as written) for the light: a mesh light samples the same points
    # from the same random numbers in both, a rectangle light would not
    write_ply(str(tmp_path / "quad.ply"), T.TriangleMesh(
        positions=np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], np.float32),
        faces=np.array([(0, 1, 2), (0, 2, 3)], np.uint32), uvs=np.array([(0, 0), (2, 0), (2, 1), (0, 1)], np.float32)))
    xml = tmp_path / "s.xml"
    xml.write_text("""<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="3"/></integrator>
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,-3.5,2" target="0,0,0" up="0,0,1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="8"/></sampler>
    <film type="hdrfilm"><integer name="width" value="40"/><integer name="height" value="30"/>
      <rfilter type="gaussian"><float name="stddev" value="0.6"/></rfilter></film>
  </sensor>
  <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
  <shape type="rectangle">
    <transform name="to_world"><scale x="2" y="1.5"/></transform>
    <bsdf type="blendbsdf">
      <texture name="weight" type="checkerboard"><rgb name="color0" value="0.1"/><rgb name="color1" value="0.9"/>
        <transform name="to_uv"><scale x="3" y="2"/><translate x="0.1" y="0.3"/></transform></texture>
      <bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="tex.png"/>
        <string name="filter_type" value="nearest"/>
        <transform name="to_uv"><scale x="2" y="3"/><translate x="0.25" y="0.5"/></transform></texture></bsdf>
      <bsdf type="roughconductor"><float name="alpha_u" value="0.05"/><float name="alpha_v" value="0.3"/>
        <string name="distribution" value="ggx"/></bsdf>
    </bsdf>
  </shape>
  <shape type="ply"><string name="filename" value="quad.ply"/>
    <transform name="to_world"><scale x="0.5"/><rotate x="1" angle="70"/><translate y="1" z="1.2"/></transform>
    <emitter type="area"><texture name="radiance" type="bitmap"><string name="filename" value="tex.png"/></texture></emitter>
  </shape>
</scene>
""")
    scene = load_mitsuba(str(xml))
    d = to_mitsuba(scene, spp=64)
    assert d["sensor"]["film"]["rfilter"] == {"type": "gaussian", "stddev": 0.6}
    blend = d["shape0"]["bsdf"]
    assert blend["weight"]["type"] == "checkerboard" and blend["weight"]["color0"] == 0.1    # parity swapped back
    assert np.allclose(np.array(blend["weight"]["to_uv"].matrix), [[3, 0, 0, 0.1], [0, 2, 0, 0.3], [0, 0, 1, 0], [0, 0, 0, 1]])
    assert np.allclose(np.array(blend["a"]["reflectance"]["to_uv"].matrix),
                       [[2, 0, 0, 0.25], [0, 3, 0, 0.5], [0, 0, 1, 0], [0, 0, 0, 1]])
    assert (blend["b"]["alpha_u"], blend["b"]["alpha_v"]) == (0.05, 0.3)
    # the two scenes spend their random numbers differently (same expectation, different
    # noise): eight seeds each, their means z-tested with the spread of the seeds
    (ours, var_ours), (theirs, var_theirs) = (_seed_mean(sc, 64) for sc in (mi.load_dict(d), mi.load_file(str(xml))))
    assert theirs.mean() > 0.1
    assert z_test(ours, var_ours, theirs, var_theirs, 512)["passed"]
    assert not z_test(ours * 1.03, var_ours, theirs, var_theirs, 512)["passed"]


def test_disk_cylinder_cube_and_textured_sphere_render_as_mitsuba_renders_them(tmp_path):
    """Mitsuba's analytic disk and cylinder, its cube mesh and a textured analytic sphere, read
    from XML: our render and, through our converter, Mitsuba's agree with Mitsuba's render of
    the XML itself (z-tests with the seeds' spread); a disk light, a texture on every shape
    (the uv conventions), a cylinder from p0, p1 and radius under a rotation."""
    import mitsuba as mi
    from tracer.scene.mitsuba_xml import load_mitsuba
    variant()
    tracer.write_image(str(tmp_path / "tex.png"), np.random.default_rng(5).random((6, 9, 3)).astype(np.float32))
    tex = '<texture name="reflectance" type="bitmap"><string name="filename" value="tex.png"/></texture>'
    xml = tmp_path / "shapes.xml"
    xml.write_text(f"""<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="3"/></integrator>
  <sensor type="perspective"><float name="fov" value="50"/>
    <transform name="to_world"><lookat origin="0,-6,3" target="0,0,0.4" up="0,0,1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="8"/></sampler>
    <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="36"/>
      <rfilter type="box"/></film>
  </sensor>
  <emitter type="constant"><rgb name="radiance" value="0.2"/></emitter>
  <shape type="disk"><transform name="to_world"><scale x="3" y="2.5"/></transform>
    <bsdf type="diffuse">{tex}</bsdf></shape>
  <shape type="cylinder"><point name="p0" x="0" y="0" z="0"/><point name="p1" x="0.3" y="0" z="1.2"/>
    <float name="radius" value="0.45"/>
    <transform name="to_world"><rotate z="1" angle="35"/><translate x="-1.3"/></transform>
    <bsdf type="twosided"><bsdf type="diffuse">{tex}</bsdf></bsdf></shape>
  <shape type="cube"><transform name="to_world"><scale value="0.4"/><rotate z="1" angle="25"/>
    <translate x="1.2" z="0.4"/></transform>
    <bsdf type="diffuse">{tex}</bsdf></shape>
  <shape type="sphere"><point name="center" x="0.1" y="0.6" z="0.5"/><float name="radius" value="0.5"/>
    <bsdf type="diffuse">{tex}</bsdf></shape>
  <shape type="disk"><transform name="to_world"><scale value="0.6"/><rotate x="1" angle="180"/>
    <translate z="2.8"/></transform>
    <emitter type="area"><rgb name="radiance" value="6"/></emitter></shape>
</scene>
""")
    scene = load_mitsuba(str(xml))
    assert [o.shape.type for o in scene.objects] == ["disk", "cylinder", "mesh", "sphere", "disk"]
    spp, runs = 64, 8
    theirs, var_theirs = _seed_mean(mi.load_file(str(xml)), spp, runs)
    assert theirs.mean() > 0.05
    r = tracer.render(scene, width=48, height=36, spp=spp * runs, sampler="independent", seed=3)
    assert z_test(r.image.astype(float), r.variance_of_mean, theirs, var_theirs, spp * runs)["passed"]
    assert not z_test(r.image * 1.03, r.variance_of_mean, theirs, var_theirs, spp * runs)["passed"]
    d = to_mitsuba(scene, spp=spp)
    trip, var_trip = _seed_mean(mi.load_dict(d), spp, runs)
    assert z_test(trip, var_trip, theirs, var_theirs, spp * runs)["passed"]


def _write_serialized(path, meshes):
    """A .serialized file of version 4 (Mitsuba's documented layout): meshes are
    (positions, faces, uvs or None), single precision, then the end-of-file dictionary."""
    import struct
    import zlib
    out, offsets = b"", []
    for k, (P, F, UV) in enumerate(meshes):
        offsets.append(len(out))
        body = struct.pack("<I", 0x1000 | (0x2 if UV is not None else 0)) + f"mesh{k}".encode() + b"\0"
        body += struct.pack("<QQ", len(P), len(F)) + np.asarray(P, "<f4").tobytes()
        body += b"" if UV is None else np.asarray(UV, "<f4").tobytes()
        body += np.asarray(F, "<u4").tobytes()
        out += struct.pack("<HH", 0x041C, 4) + zlib.compress(body)
    out += b"".join(struct.pack("<Q", o) for o in offsets) + struct.pack("<I", len(meshes))
    path.write_bytes(out)


def test_serialized_meshes_read_as_mitsuba_reads_them(tmp_path):
    """The second mesh of a .serialized file (shape_index), its uv as written and its vertex
    normals computed as Mitsuba computes them: our render agrees with Mitsuba's of the XML."""
    import mitsuba as mi
    from tracer.scene import SceneError
    from tracer.scene.mitsuba_xml import load_mitsuba
    variant()
    # a coarse sphere (vertex normals matter) with a uv of its own
    th, ph = np.meshgrid(np.linspace(0.2, np.pi - 0.2, 7), np.linspace(0, 2 * np.pi, 9)[:-1], indexing="ij")
    P = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    UV = np.stack([ph / (2 * np.pi), th / np.pi], -1).reshape(-1, 2)
    F = []
    for i in range(6):
        for j in range(8):
            a, b, c, d = i * 8 + j, i * 8 + (j + 1) % 8, (i + 1) * 8 + j, (i + 1) * 8 + (j + 1) % 8
            F += [(a, c, b), (b, c, d)]
    quad = (np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]), np.array([(0, 1, 2), (0, 2, 3)]), None)
    _write_serialized(tmp_path / "m.serialized", [quad, (P, np.array(F), UV)])
    tracer.write_image(str(tmp_path / "tex.png"), np.random.default_rng(7).random((5, 8, 3)).astype(np.float32))
    xml = tmp_path / "s.xml"
    xml.write_text("""<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="2"/></integrator>
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,-4,1.5" target="0,0,0" up="0,0,1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="8"/></sampler>
    <film type="hdrfilm"><integer name="width" value="40"/><integer name="height" value="30"/><rfilter type="box"/></film>
  </sensor>
  <emitter type="point"><point name="position" x="2" y="-3" z="3"/><rgb name="intensity" value="30"/></emitter>
  <emitter type="constant"><rgb name="radiance" value="0.1"/></emitter>
  <shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="1"/>
    <bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="tex.png"/>
      <string name="filter_type" value="nearest"/></texture></bsdf></shape>
</scene>
""")
    scene = load_mitsuba(str(xml))
    assert len(scene.objects[0].shape.data.faces) == len(F) and scene.objects[0].shape.data.normals is not None
    spp, runs = 64, 8
    theirs, var_theirs = _seed_mean(mi.load_file(str(xml)), spp, runs)
    r = tracer.render(scene, width=40, height=30, spp=spp * runs, sampler="independent", seed=3)
    assert theirs.mean() > 0.05
    assert z_test(r.image.astype(float), r.variance_of_mean, theirs, var_theirs, spp * runs)["passed"]
    # damaged files: a clear error naming the file and the line
    (tmp_path / "m.serialized").write_bytes((tmp_path / "m.serialized").read_bytes()[:40])
    with pytest.raises(SceneError, match=r"s.xml: line 10: m.serialized: .*(damaged|ends early|out of range)"):
        load_mitsuba(str(xml))


def test_tessellation_of_sdfs_and_height_fields_for_mitsuba():
    """The converter's meshes for the shapes Mitsuba lacks: closed, oriented outward, on the
    surface to within the reported error, which shrinks with the resolution."""
    import tracer.sdf as S
    from validation.mitsuba.tessellate import heightfield_mesh, sdf_mesh
    sphere = T.Sdf(root=S.sphere(0.5))
    m, err = sdf_mesh(sphere, 48)
    assert err < 2e-3
    assert np.abs(np.linalg.norm(m.positions, axis=1) - 0.5).max() < 1e-5      # vertices on the surface
    e = np.sort(np.concatenate([m.faces[:, [0, 1]], m.faces[:, [1, 2]], m.faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert np.all(counts == 2)                                                  # closed: no cracks
    P = m.positions[m.faces].astype(float)
    outward = (np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]) * P.mean(1)).sum(1)
    assert np.all(outward > 0)
    _, finer = sdf_mesh(sphere, 96)
    assert finer < err / 2.5                                                    # second order
    hf = T.Heightfield(size=(2.0, 2.0), function="sines", height=0.2, frequency=3.0, method="safe")
    _, e1 = heightfield_mesh(hf, 32)
    _, e2 = heightfield_mesh(hf, 64)
    assert e2 < e1 / 2.5 and e2 < 5e-3
    with pytest.raises(NotConvertible, match="unbounded"):
        to_mitsuba(T.Scene(objects=[T.Object(shape=T.Sdf(root=S.plane()), material=T.DiffuseMaterial())]), spp=1)
    report = {}
    to_mitsuba(T.Scene(objects=[T.Object(shape=sphere, material=T.DiffuseMaterial())]), spp=1, tessellation=32,
               report=report)
    assert report["tessellation"][0]["shape"] == "sdf" and report["tessellation"][0]["error"] < 5e-3


@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_lens_shift_renders_as_mitsubas_off_axis_view(kind):
    """Our lens shift against Mitsuba's principal point offset (perspective) and a moved view
    (orthographic), through the converter; and the shift moves the image as a translation."""
    s = V.point_light_scene()
    if kind == "orthographic":
        s.camera = T.OrthographicCamera(position=(0, -4, 2.5), look_at=(0, 0, 0.4), size=2.0)
    s.camera.shift = (0.2, -0.1)
    from validation.compare import compare
    res = compare(s, 48, 32, 128)
    assert res["passed"], res["fraction_passing"]
    s.camera.shift = (0.0, 0.0)
    a = tracer.render(s, width=48, height=32, spp=64).image
    s.camera.shift = (0.25, 0.0)       # a quarter of the width: 12 pixels
    b = tracer.render(s, width=48, height=32, spp=64).image
    assert np.abs(a[:, 12:] - b[:, :-12]).mean() < 0.1 * np.abs(a[:, 12:] - b[:, 12:]).mean()
