"""Mitsuba 3 XML import and Mitsuba's own render tests (a first slice)."""
from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

import tracer
from tracer.scene import types as T
from tracer.scene import SceneError
from tracer.scene.affine import placements
from tracer.scene.mitsuba_xml import load_mitsuba
from validation import mitsuba_suite as M

SUITE = M.suite_dir()
needs_suite = pytest.mark.skipif(SUITE is None, reason="shared/mitsuba-tests is not beside this checkout")


PASSING = ["floating_sphere/test_directional_direct.xml", "orthographic_sensor/test_orthographic_path.xml",
           "instancing/test_instancing_path.xml", "infinite_mirrors/scene_path.xml",
           "bsdf_spheres/test_textured_diffuse_path.xml", "bsdf_spheres/test_roughdielectric_path.xml",
           "bsdf_spheres/test_roughplastic_linear_path.xml", "bsdf_spheres/test_roughplastic_nonlinear_path.xml",
           "bsdf_spheres/test_pointlight_path.xml", "texture_interp/test_texture_interp_direct.xml",
           "mesh_attributes/test_mesh_attributes_3_vertex_direct.xml",
           "mesh_attributes/test_mesh_attributes_1_face_direct.xml", "bsdf_spheres/test_normalmap_path.xml",
           "bsdf_spheres/test_bumpmap_path.xml", "bsdf_spheres/test_normalmap_roughconductor_path.xml",
           "bsdf_spheres/test_textured_roughconductor_path.xml", "projector/test_projector_textured_direct.xml",
           "various_emitters/test_various_emitters_ptracer.xml", "spot_light/test_spot_direct.xml",
           "bsdf_spheres/test_texturedprincipled1_path.xml", "bsdf_spheres/test_texturedprincipled2_path.xml",
           "bsdf_spheres/test_texturedprincipledthin_path.xml"]
# (pointlight's sphere_grid has every material kind and a mask; the other three sphere_grid
# scenes run in the full suite)


@needs_suite
@pytest.mark.parametrize("name", PASSING)
def test_scenes_pass_mitsubas_own_reference(name):
    res = M.run_scene(os.path.join(SUITE, name))
    assert res["status"] == "pass", res.get("fraction_passing")
    # and the test has power: 3 % too bright fails it (as Mitsuba's does), except on
    # various_emitters, whose image is mostly black at 61 spp against a particle tracer's noisy
    # reference: the rule counts the reference's variance only, and since our light choice weighs
    # each of its eight lights at the shading point our image is far less noisy than that
    # reference, so a scaled image is judged by the reference's noise alone: 25 % fails it (15 %
    # did not, 20 % just does; Mitsuba's own render of the round trip below still fails at 10 %)
    factor = 1.25 if "various_emitters" in name else 1.03
    assert M.z_test(res["image"] * factor, res["ref"], res["var"], res["spp"]) < 0.9975


# the round trip on a scene per converter feature: image textures with to_uv and the uv flip
# (textured_diffuse, texture_interp), normal and bump maps, textured and anisotropic roughness,
# mesh attributes on a blend weight, the textured projector, the sphere grid of every material
# kind with a mask (pointlight), area lights and a spot (various_emitters), instances, and
# Mitsuba's default Gaussian pixel filter (all of them)
ROUND_TRIP = ["bsdf_spheres/test_textured_diffuse_path.xml", "texture_interp/test_texture_interp_direct.xml",
              "bsdf_spheres/test_normalmap_path.xml", "bsdf_spheres/test_bumpmap_path.xml",
              "bsdf_spheres/test_textured_roughconductor_path.xml",
              "bsdf_spheres/test_normalmap_roughconductor_path.xml",
              "mesh_attributes/test_mesh_attributes_1_face_direct.xml", "projector/test_projector_textured_direct.xml",
              "bsdf_spheres/test_pointlight_path.xml", "instancing/test_instancing_path.xml",
              "various_emitters/test_various_emitters_ptracer.xml", "bsdf_spheres/test_texturedprincipled2_path.xml",
              "bsdf_spheres/test_texturedprincipledthin_path.xml"]


@needs_suite
@pytest.mark.parametrize("name", ROUND_TRIP)
def test_round_trip_through_our_converter_renders_the_reference_in_mitsuba(name):
    xml = os.path.join(SUITE, name)
    rt = M.round_trip(xml, original=False)
    assert rt["status"] == "pass", rt.get("fraction_passing", rt.get("reason"))
    factor = 1.10 if "various_emitters" in name else 1.03
    assert M.z_test(rt["image"] * factor, rt["ref"], rt["var"], rt["spp"]) < 0.9975


@needs_suite
def test_unsupported_plugins_are_named_with_file_and_line():
    # various_shapes: the first thing it uses that we do not have (see the suite's table), and
    # the table's list of all of them
    xml = os.path.join(SUITE, "various_shapes", "test_various_shapes_path.xml")
    with pytest.raises(SceneError, match=r"test_various_shapes_path.xml: line \d+: "):
        load_mitsuba(xml)
    res = M.run_scene(xml)
    assert res["status"] == "unsupported" and "line" in res["reason"]
    assert "shape plugin 'sdfgrid'" in res["missing"]
    assert sum(m.startswith("file ") for m in res["missing"]) == 4


def test_missing_lists_every_unknown_plugin_and_absent_file(tmp_path):
    from tracer.scene.mitsuba_xml import missing
    xml = tmp_path / "m.xml"
    xml.write_text('<scene version="3.0.0"><shape type="hair"/><shape type="ply">'
                   '<string name="filename" value="none.ply"/><bsdf type="diffuse"/></shape>'
                   '<shape type="sphere"><bsdf type="hair"/></shape></scene>')
    assert missing(str(xml)) == ["shape plugin 'hair'", "file none.ply (not in this copy)", "bsdf plugin 'hair'"]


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
    odd.write_text('<scene version="3.0.0">\n<sensor type="perspective"/>\n<shape type="sdfgrid"/>\n</scene>\n')
    with pytest.raises(SceneError, match=r"line 3: unsupported shape plugin 'sdfgrid'"):
        tracer.load_scene(str(odd))


@pytest.mark.parametrize("kind, ours", [("independent", "independent"), ("stratified", "stratified"),
                                         ("multijitter", "stratified"), ("ldsampler", "sobol")])
def test_mitsuba_samplers_map_to_ours_with_mitsubas_sample_counts(kind, ours, tmp_path):
    """A scene's <sampler> is honoured: each of Mitsuba's four samplers maps to ours of the same
    construction, with the sample count Mitsuba itself renders (its samplers round the count: to a
    square, to a multi-jittered grid, to a power of four), checked against Mitsuba's own."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    for n in (1, 3, 5, 10, 16, 17, 100):
        xml = tmp_path / f"s{n}.xml"
        xml.write_text(f"""<scene version="3.0.0">
  <sensor type="perspective"><sampler type="{kind}"><integer name="sample_count" value="{n}"/></sampler>
    <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
  <shape type="sphere"/>
</scene>
""")
        s = tracer.load_scene(str(xml))
        assert s.render.sampler == ours
        assert s.render.spp == mi.load_dict({"type": kind, "sample_count": n}).sample_count(), (kind, n)
    bad = tmp_path / "bad.xml"
    bad.write_text('<scene version="3.0.0">\n<sensor type="perspective">\n<sampler type="orthogonal"/>\n'
                   '</sensor>\n</scene>\n')
    with pytest.raises(SceneError, match="line 3"):
        tracer.load_scene(str(bad))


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
    tent = tmp_path / "g.xml"
    tent.write_text(xml.read_text().replace('<rfilter type="box"/>', '<rfilter type="tent"><float name="radius" '
                                                                      'value="1.5"/></rfilter>'))
    rs = tracer.load_scene(str(tent)).render
    assert (rs.pixel_filter, rs.filter_radius) == ("tent", 1.5)
    tent.write_text(xml.read_text().replace('<rfilter type="box"/>', '<rfilter type="tent"><float name="width" '
                                                                      'value="2"/></rfilter>'))
    g = subprocess.run([sys.executable, "-m", "tracer", "render", str(tent)], capture_output=True, text=True)
    assert g.returncode == 2 and "rfilter 'tent' has no property 'width' (it reads radius)" in g.stderr
    tent.write_text(xml.read_text().replace('<rfilter type="box"/>', '<rfilter type="sinc"/>'))
    g = subprocess.run([sys.executable, "-m", "tracer", "render", str(tent)], capture_output=True, text=True)
    assert g.returncode == 2 and "sinc" in g.stderr
    assert tracer.load_scene(str(xml).replace("d.xml", "d.xml")).render.pixel_filter == "box"
    bad = subprocess.run([sys.executable, "-m", "tracer", "render", "card", "-D", "x=1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "-D applies to Mitsuba XML scenes only" in bad.stderr


mi = pytest.importorskip("mitsuba")


TO_UV = {"scaled": '<scale x="2" y="1.5"/><translate x="-.3" y=".2"/>',
         "rotated": '<scale x="2" y="1.5"/><rotate z="1" angle="30"/><translate x="-.3" y=".2"/>',
         "flipped and rotated": '<scale x="-1.2" y="0.8"/><rotate z="1" angle="-115"/><translate x=".1"/>'}


@pytest.mark.parametrize("filt", ["bilinear", "nearest"])
@pytest.mark.parametrize("wrap", ["repeat", "mirror", "clamp"])
@pytest.mark.parametrize("uv_map", sorted(TO_UV))
def test_bitmap_and_checkerboard_follow_mitsubas_conventions(tmp_path, filt, wrap, uv_map):
    """Our textures, imported from Mitsuba XML, against Mitsuba's own evaluation at the same
    surface uv (ours carries (u, 1 - v)), to_uv included (scaled, and rotated: a rotation was refused
    before), at random points in and out of [0, 1]."""
    from tracer import _core
    from tracer.scene.pack import pack_scene
    mi.set_variant("scalar_rgb")
    rng = np.random.default_rng(3)
    img = (rng.random((5, 7, 3)) * 255).astype(np.uint8)
    import OpenImageIO as oiio
    out = oiio.ImageOutput.create(str(tmp_path / "t.png"))
    out.open(str(tmp_path / "t.png"), oiio.ImageSpec(7, 5, 3, oiio.UINT8))
    out.write_image(img)
    out.close()
    to_uv = f'<transform name="to_uv">{TO_UV[uv_map]}</transform>'
    texs = {"bitmap": f'<texture type="bitmap" name="reflectance"><string name="filename" value="t.png"/>'
                      f'<string name="filter_type" value="{filt}"/><string name="wrap_mode" value="{wrap}"/>{to_uv}</texture>',
            "checkerboard": f'<texture type="checkerboard" name="reflectance"><rgb name="color0" value="0.9, 0.1, 0.3"/>'
                            f'{to_uv}</texture>'}
    uv = rng.uniform(-1.3, 2.2, (2000, 2))
    for kind, tex in texs.items():
        xml = tmp_path / f"{kind}.xml"
        xml.write_text(f"""<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="40"/>
    <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/><rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle"><bsdf type="diffuse">{tex}</bsdf></shape>
</scene>""")
        ours_tex = load_mitsuba(str(xml)).objects[0].material.reflectance
        packed = pack_scene(T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=ours_tex))]))
        row = packed.textures[int(packed.materials[0][1])]
        px = np.ascontiguousarray(ours_tex.pixels if kind == "bitmap" else np.zeros((1, 1, 3)), np.float32)
        got = np.empty((len(uv), 3))
        _core.texture_probe(row, px, px.shape[1], px.shape[0], np.ascontiguousarray(np.c_[uv[:, 0], 1 - uv[:, 1]]), got)
        standalone = tex.replace(' name="reflectance"', ' version="3.0.0"', 1)
        mt = mi.load_string(standalone.replace('value="t.png"', 'value="' + str(tmp_path / "t.png") + '"'))
        si = mi.SurfaceInteraction3f()
        want = np.empty_like(got)
        for i, (u, v) in enumerate(uv):
            si.uv = mi.Point2f(u, v)
            want[i] = np.array(mt.eval(si))
        # exact up to float32 texel storage; checker squares may differ only exactly on their edges
        assert np.allclose(got, want, atol=2e-6), (kind, np.abs(got - want).max())


@needs_suite
def test_obj_meshes_read_as_mitsuba_reads_them():
    """One vertex per distinct (v, vt, vn) triple, texcoords, and Mitsuba's angle-weighted
    normals where the file has none: the same vertices, uvs and normals as Mitsuba's mesh."""
    from tracer.scene.mitsuba_xml import _obj
    mi.set_variant("scalar_rgb")
    common = os.path.join(SUITE, "..", "..", "common", "meshes")
    for name in ("sphere.obj", "rectangle.obj"):
        ours = _obj(os.path.join(common, name))
        theirs = mi.load_dict({"type": "obj", "filename": os.path.join(common, name)})
        p = np.array(theirs.vertex_positions_buffer()).reshape(-1, 3)
        n = np.array(theirs.vertex_normals_buffer()).reshape(-1, 3)
        uv = np.array(theirs.vertex_texcoords_buffer()).reshape(-1, 2)
        f = np.array(theirs.faces_buffer()).reshape(-1, 3)
        assert len(ours.positions) == len(p) and len(ours.faces) == len(f)
        # match vertices by position + uv (the two loaders may number them differently)
        key = lambda P, U: np.round(np.c_[P, U], 5)
        a = np.lexsort(key(ours.positions, np.c_[ours.uvs[:, 0], 1 - ours.uvs[:, 1]]).T)
        b = np.lexsort(key(p, uv).T)
        assert np.allclose(ours.positions[a], p[b], atol=1e-6)
        assert np.allclose(ours.normals[a], n[b], atol=1e-4), name


@pytest.mark.parametrize("spec", ["400:0.78, 500:0.78, 600:0.78, 700:0.78", "400:0.1, 500:0.5, 600:0.9, 700:0.2",
                                  "400:0, 500:8, 600:15.6, 700:18.4", "0.6"])
def test_spectra_convert_to_rgb_as_mitsuba_does(spec, tmp_path):
    """Reflectance (D65-weighted, clipped) and emission (as given) spectra against Mitsuba's
    own RGB-mode values: a diffuse BSDF's albedo and an area emitter's radiance."""
    mi.set_variant("scalar_rgb")
    b = mi.load_string(f'<bsdf version="3.0.0" type="diffuse"><spectrum name="reflectance" value="{spec}"/></bsdf>')
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(0, 0, 1)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    albedo = np.array(b.eval(mi.BSDFContext(), si, mi.Vector3f(0, 0, 1))) * np.pi
    shape = mi.load_string('<shape version="3.0.0" type="rectangle"><emitter type="area">'
                           f'<spectrum name="radiance" value="{spec}"/></emitter></shape>')
    si.n = mi.Normal3f(0, 0, 1)
    radiance = np.array(shape.emitter().eval(si))
    xml = tmp_path / "s.xml"
    xml.write_text(f"""<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="40"/>
  <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/><rfilter type="box"/></film></sensor>
  <shape type="rectangle"><bsdf type="diffuse"><spectrum name="reflectance" value="{spec}"/></bsdf>
    <emitter type="area"><spectrum name="radiance" value="{spec}"/></emitter></shape></scene>""")
    o = load_mitsuba(str(xml)).objects[0]
    assert np.allclose(o.material.reflectance, albedo, rtol=3e-4, atol=1e-6)
    assert np.allclose(o.emitter.radiance, radiance, rtol=5e-4 if ":" not in spec else 2e-5, atol=1e-6)


def test_mesh_attributes_read_render_and_survive_a_save(tmp_path):
    """PLY colour properties become vertex_/face_ attributes; an attribute texture colours a
    mesh by them (face: constant per triangle, vertex: interpolated); saving the scene writes
    them back to the PLY, so the saved scene renders the same."""
    from tracer.scene.ply import read_ply, write_ply
    P = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], np.float32)
    quads = T.TriangleMesh(positions=P, faces=np.array([(0, 1, 2), (0, 2, 3)], np.uint32),
                           attributes={"vertex_color": np.array([(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]),
                                       "face_weight": np.array([[0.25], [0.75]])})
    write_ply(str(tmp_path / "q.ply"), quads)
    back = read_ply(str(tmp_path / "q.ply"))
    assert set(back.attributes) == {"vertex_color", "face_weight"}
    assert np.allclose(back.attributes["vertex_color"], quads.attributes["vertex_color"])
    assert np.allclose(back.attributes["face_weight"], quads.attributes["face_weight"])
    cam = T.OrthographicCamera(position=(0.5, 0.5, 2), look_at=(0.5, 0.5, 0), up=(0, 1, 0), size=0.5, fov_axis="x")
    for name in ("vertex_color", "face_weight"):
        s = T.Scene(objects=[T.Object(shape=T.Mesh(data=back, smooth=False),
                                      material=T.DiffuseMaterial(reflectance=T.AttributeTexture(name=name)))],
                    camera=cam)
        r = tracer.render(s, width=8, height=8, spp=1, aovs=["albedo"])
        alb = r.aovs["albedo"]
        if name == "face_weight":
            # triangle (0, 1, 2) lies below the diagonal y = x, (0, 2, 3) above it
            assert np.allclose(alb[7, 6], 0.25) and np.allclose(alb[0, 1], 0.75)
        else:
            # near vertex 1 (x=1, y=0: bottom right) the colour is mostly green
            assert alb[7, 7, 1] > 0.7 and alb[7, 7, 0] < 0.2
        tracer.save_scene(s, str(tmp_path / f"{name}.json"))
        again = tracer.render(tracer.load_scene(str(tmp_path / f"{name}.json")), width=8, height=8, spp=1,
                              aovs=["albedo"])
        assert np.array_equal(again.aovs["albedo"], alb)



def test_the_named_conductor_table_is_mitsubas():
    from tracer.scene.conductors import CONDUCTORS
    mi.set_variant("scalar_rgb")
    for name in ("Al", "Au", "a-C", "Cu", "W"):
        p = mi.traverse(mi.load_dict({"type": "conductor", "material": name}))
        eta, k = CONDUCTORS[name]
        assert np.allclose(eta, np.array(p["eta.value"]), rtol=1e-6) and np.allclose(k, np.array(p["k.value"]), rtol=1e-6)


def test_scalar_checkerboards_follow_mitsubas_eval_1(tmp_path):
    """Mitsuba's checkerboard evaluates as a scalar (roughness, opacity, blend weight) with the
    opposite parity to its colour evaluation; the importer follows each use."""
    mi.set_variant("scalar_rgb")
    t = mi.load_dict({"type": "checkerboard", "color0": 0.05, "color1": 0.3})
    si = mi.SurfaceInteraction3f()
    si.uv = mi.Point2f(0.25, 0.25)
    assert abs(t.eval_1(si) - 0.3) < 1e-6 and abs(t.eval(si)[0] - 0.05) < 1e-6
    xml = tmp_path / "c.xml"
    xml.write_text("""<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="40"/>
  <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/><rfilter type="box"/></film></sensor>
  <shape type="rectangle"><bsdf type="roughconductor">
    <texture name="alpha" type="checkerboard"><float name="color0" value="0.05"/><float name="color1" value="0.3"/></texture>
  </bsdf></shape>
  <shape type="rectangle"><bsdf type="diffuse">
    <texture name="reflectance" type="checkerboard"><float name="color0" value="0.05"/><float name="color1" value="0.3"/></texture>
  </bsdf></shape></scene>""")
    s = load_mitsuba(str(xml))
    assert s.objects[0].material.alpha_texture.color0 == (0.3, 0.3, 0.3)
    assert s.objects[1].material.reflectance.color0 == (0.05, 0.05, 0.05)


def _ramp_image() -> np.ndarray:
    """A 4 x 2 image whose every texel differs: (column + 1, row + 1, 0.5)."""
    j, i = np.mgrid[0:2, 0:4]
    return np.stack([i + 1, j + 1, np.full(i.shape, 0.5)], -1).astype(np.float32)


def test_projector_matches_mitsubas_projector(tmp_path):
    """The projector's image mapping (left/up axes, fov along x, height by the image aspect)
    and its scale (pi x irradiance on a facing plane one unit away), point by point against
    Mitsuba's own projector emitter."""
    import tracer as tr
    mi.set_variant("scalar_rgb")
    img = _ramp_image()
    em = mi.load_dict({"type": "projector", "fov": 90, "scale": 2.0,
                       "irradiance": {"type": "bitmap", "bitmap": mi.Bitmap(img), "filter_type": "nearest", "raw": True},
                       "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 1], target=[0, 0, 0], up=[0, 1, 0])})
    light = T.ProjectorLight(position=(0, 0, 1), look_at=(0, 0, 0), up=(0, 1, 0), fov=90, aspect=2.0, intensity=2.0,
                             irradiance=T.ImageTexture(pixels=img, scale=(1.0, 1.0), offset=(0.0, 0.0),
                                                       filter="nearest", colorspace="linear"))
    # a diffuse white floor seen straight down: pixel value = rho / pi * E, E = irradiance arriving
    pts = [(0.8, 0.05), (-0.3, -0.1), (0.07, 0.3), (0.9, 0.45), (0.2, -0.2)]   # off texel edges
    for x, y in pts:
        it = mi.Interaction3f()
        it.p = mi.Point3f(x, y, 0)
        _, want = em.sample_direction(it, mi.Point2f(0.5, 0.5))
        want = np.array(want) * (1.0 / np.sqrt(x * x + y * y + 1))          # times cos at the floor
        s = T.Scene(objects=[T.Object(shape=T.Plane(), material=T.DiffuseMaterial(reflectance=(1.0, 1.0, 1.0)))],
                    lights=[light], camera=T.OrthographicCamera(position=(x, y, 3), look_at=(x, y, 0), up=(0, 1, 0),
                                                                 size=1e-4, fov_axis="x"))
        s.render.integrator = "path"
        got = tr.render(s, width=1, height=1, spp=1, max_depth=2).image[0, 0] * np.pi
        assert np.allclose(got, want, rtol=1e-4), ((x, y), got, want)


def test_spot_texture_matches_mitsubas_spot():
    import tracer as tr
    mi.set_variant("scalar_rgb")
    img = _ramp_image()
    em = mi.load_dict({"type": "spot", "cutoff_angle": 40, "beam_width": 40, "intensity": 2.0,
                       "texture": {"type": "bitmap", "bitmap": mi.Bitmap(img), "filter_type": "nearest", "raw": True},
                       "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 1], target=[0, 0, 0], up=[0, 1, 0])})
    light = T.SpotLight(position=(0, 0, 1), look_at=(0, 0, 0), up=(0, 1, 0), cutoff_angle=40, beam_width=40, intensity=2.0,
                        texture=T.ImageTexture(pixels=img, filter="nearest", colorspace="linear"))
    for x, y in ((0.5, 0.05), (-0.2, 0.07), (0.05, 0.4), (0.06, -0.4), (-0.5, -0.3)):
        it = mi.Interaction3f()
        it.p = mi.Point3f(x, y, 0)
        _, want = em.sample_direction(it, mi.Point2f(0.5, 0.5))
        want = np.array(want) / np.sqrt(x * x + y * y + 1)
        s = T.Scene(objects=[T.Object(shape=T.Plane(), material=T.DiffuseMaterial(reflectance=(1.0, 1.0, 1.0)))],
                    lights=[light], camera=T.OrthographicCamera(position=(x, y, 3), look_at=(x, y, 0), up=(0, 1, 0),
                                                                 size=1e-4, fov_axis="x"))
        s.render.integrator = "path"
        got = tr.render(s, width=1, height=1, spp=1, max_depth=2).image[0, 0] * np.pi
        assert np.allclose(got, want, rtol=1e-4), ((x, y), got, want)


@needs_suite
@pytest.mark.parametrize("name", ["bsdf_spheres/test_normalmap_identity_roughconductor_path.xml",
                                  "bsdf_spheres/test_texturedprincipled1_path.xml",
                                  "various_emitters/test_various_emitters_ptracer.xml",
                                  "mesh_attributes/test_mesh_attributes_1_face_direct.xml"])
def test_imported_scenes_save_in_our_format_and_render_the_same(tmp_path, name):
    """Mitsuba XML -> our scene -> our JSON (meshes as PLY, in-memory images such as a
    rawconstant normal map as EXR, every texture slot) -> the same image, bit for bit."""
    scene = load_mitsuba(os.path.join(SUITE, name))
    tracer.save_scene(scene, str(tmp_path / "scene.json"))
    again = tracer.load_scene(str(tmp_path / "scene.json"))
    a = tracer.render(scene, width=32, height=24, spp=8, seed=1).image
    b = tracer.render(again, width=32, height=24, spp=8, seed=1).image
    assert np.array_equal(a, b)


SCENE_HEAD = """<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,-4,0" target="0,0,0" up="0,0,1"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
  </sensor>
"""


def test_references_resolve_in_any_order(tmp_path):
    """As Mitsuba builds the whole tree first: a shape refers to an area emitter and a BSDF
    defined after it at the top level (a canonical published scene's layout), and a BSDF refers
    to a texture defined later in an included file."""
    (tmp_path / "inc.xml").write_text("""<scene version="3.0.0">
  <texture type="checkerboard" id="chk"><rgb name="color0" value="0.1"/><rgb name="color1" value="0.9"/></texture>
</scene>""")
    xml = tmp_path / "fwd.xml"
    xml.write_text(SCENE_HEAD + """
  <shape type="sphere"><point name="center" x="0" y="0" z="2"/><float name="radius" value="0.5"/>
    <ref id="lamp"/><ref id="white"/></shape>
  <shape type="sphere"><ref id="wood"/></shape>
  <emitter type="area" id="lamp"><rgb name="radiance" value="5"/></emitter>
  <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8"/></bsdf>
  <bsdf type="diffuse" id="wood"><ref name="reflectance" id="chk"/></bsdf>
  <include filename="inc.xml"/>
</scene>""")
    s = load_mitsuba(str(xml))
    lamp, ball = s.objects
    assert lamp.emitter is not None and lamp.emitter.radiance == (5.0, 5.0, 5.0)
    assert isinstance(ball.material.reflectance, T.CheckerTexture) and ball.emitter is None
    assert not s.lights                         # the area emitter is the shape's, not a light of its own


def test_a_shapegroups_instances_are_one_object_each_member(tmp_path):
    """A shapegroup (a sphere and a cube) placed by three instances loads as two objects, each
    with the three instances' to_world (after the member's own), where it was six objects; it
    renders as the six objects do, and an instance's singular or non-similar (for the sphere)
    to_world is refused with its line."""
    group = """<shape type="shapegroup" id="g">
    <shape type="sphere"><point name="center" x="0" y="0" z="0.5"/><float name="radius" value="0.3"/></shape>
    <shape type="cube"><transform name="to_world"><scale value="0.2"/><translate z="-0.4"/></transform></shape>
  </shape>"""
    places = ['<translate x="-1"/>', '<rotate z="1" angle="30"/><scale value="1.2"/>', '<translate x="1" z="0.2"/>']
    inst = "".join(f'<shape type="instance"><ref id="g"/><transform name="to_world">{t}</transform></shape>\n'
                   for t in places)
    light = '<emitter type="point"><point name="position" x="1" y="-2" z="3"/><rgb name="intensity" value="10"/></emitter>'
    xml = tmp_path / "g.xml"
    xml.write_text(SCENE_HEAD + group + inst + light + "</scene>")
    s = load_mitsuba(str(xml))
    assert [o.shape.type for o in s.objects] == ["sphere", "mesh"]
    assert all(o.instances.shape == (3, 16) for o in s.objects)
    ball, cube = (placements(o.transform, o.instances) for o in s.objects)
    centre = np.asarray(s.objects[0].shape.center)
    np.testing.assert_allclose(ball[:, :3, :3] @ centre + ball[:, :3, 3], [(-1, 0, 0.5), (0, 0, 0.6), (1, 0, 0.7)],
                               atol=1e-6)
    pos = s.objects[1].shape.data.positions.astype(float) @ np.asarray(s.objects[1].transform).reshape(4, 4)[:3, :3].T
    mid = (pos.min(0) + pos.max(0)) / 2                       # the cube's own to_world: a 0.4 m cube at z -0.4
    np.testing.assert_allclose(cube[:, :3, :3] @ mid + cube[:, :3, 3], [(-1, 0, -0.4), (0, 0, -0.48), (1, 0, -0.2)],
                               atol=1e-6)
    np.testing.assert_allclose(np.cbrt(np.linalg.det(cube[:, :3, :3])) * np.ptp(pos[:, 0]), [0.4, 0.48, 0.4], rtol=1e-6)
    flat = T.Scene(camera=s.camera, render=s.render, background=s.background, lights=s.lights,
                   objects=[dataclasses.replace(o, instances=None, transform=tuple(W.ravel()))
                            for o in s.objects for W in placements(o.transform, o.instances)])
    a = tracer.render(flat, width=24, height=24, spp=4, seed=1).image
    b = tracer.render(s, width=24, height=24, spp=4, seed=1).image
    np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-6)
    assert a.mean() > 0.01
    for bad, says in (('<scale x="0"/>', "singular"), ('<scale x="2"/>', "similarity")):
        xml.write_text(SCENE_HEAD + group + inst +
                       f'<shape type="instance"><ref id="g"/><transform name="to_world">{bad}</transform></shape>\n'
                       + "</scene>")
        with pytest.raises(SceneError, match=f"line 12: .*{says}"):
            load_mitsuba(str(xml))


@pytest.mark.parametrize("body,match", [
    ('<shape type="sphere"><ref id="nowhere"/></shape>', r'line 6: <ref id="nowhere"> names nothing in the scene'),
    ('<bsdf type="diffuse" id="a"><rgb name="reflectance" value="0.5"/></bsdf>\n'
     '  <bsdf type="diffuse" id="a"><rgb name="reflectance" value="0.5"/></bsdf>', r"id 'a' is defined twice \(first at line 6\)"),
    ('<bsdf type="blendbsdf" id="x"><ref id="y"/><ref id="y"/></bsdf>\n'
     '  <bsdf type="blendbsdf" id="y"><ref id="x"/><ref id="x"/></bsdf>\n'
     '  <shape type="sphere"><ref id="x"/></shape>', r"makes a cycle: x -> y -> x"),
    ('<emitter type="area"><rgb name="radiance" value="1"/></emitter>', r"area emitter at the top level needs an id"),
])
def test_bad_references_name_the_line_and_the_id(tmp_path, body, match):
    xml = tmp_path / "bad.xml"
    xml.write_text(SCENE_HEAD + "  " + body + "\n</scene>")
    with pytest.raises(SceneError, match=match):
        load_mitsuba(str(xml))


def test_an_include_cycle_is_an_error_not_a_hang(tmp_path):
    (tmp_path / "a.xml").write_text('<scene version="3.0.0"><include filename="b.xml"/></scene>')
    (tmp_path / "b.xml").write_text('<scene version="3.0.0"><include filename="a.xml"/></scene>')
    xml = tmp_path / "top.xml"
    xml.write_text(SCENE_HEAD + '  <include filename="a.xml"/>\n</scene>')
    with pytest.raises(SceneError, match="nest deeper than 64"):
        load_mitsuba(str(xml))


@pytest.mark.parametrize("transform,match", [
    ('<matrix value="1 2 3"/>', r"<matrix value=\"1 2 3\">: expected 9 or 16 finite numbers"),
    ('<translate value="1 x 2"/>', r"not a list of numbers"),
    ('<rotate x="0" y="0" z="0" angle="30"/>', r"<rotate> has no axis"),
    ('<scale value="nan"/>', r"expected 1 or 3 finite numbers"),
    ('<lookat origin="0,0,0" target="0,0,0"/>', r"origin and target are the same point"),
    ('<lookat origin="0,0,0" target="0,0,1" up="0,0,1"/>', r"up is parallel"),
    ('<scale value="0"/>', r"imported as objects\[0\]\.shape\.radius: must be > 0"),
])
def test_bad_transforms_are_refused_with_the_line(tmp_path, transform, match):
    """What the fuzzer (tools/fuzz_mitsuba.py) found crashing the importer: a transform step with
    the wrong count of numbers, text for a number, a zero axis, a degenerate look-at, and a
    zero scale (a sphere of radius 0: refused by the scene format's rules, named as imported)."""
    xml = tmp_path / "t.xml"
    xml.write_text(SCENE_HEAD + f'  <shape type="sphere"><transform name="to_world">{transform}</transform></shape>\n</scene>')
    with pytest.raises(SceneError, match=match) as e:
        load_mitsuba(str(xml))
    assert str(e.value).startswith(str(xml))


def test_an_include_that_is_a_directory_is_an_error(tmp_path):
    xml = tmp_path / "d.xml"
    (tmp_path / "sub").mkdir()
    xml.write_text(SCENE_HEAD + '  <include filename="sub"/>\n</scene>')
    with pytest.raises(SceneError, match="include 'sub': file not found"):
        load_mitsuba(str(xml))


def test_the_scenes_own_properties_load_as_in_mitsuba_and_others_are_refused(tmp_path):
    """Mitsuba 3's scene takes a few properties of its own (acceleration-structure settings, as in
    published scenes that ask Embree for robust intersections): both renderers load such a scene;
    a property the scene does not take, or one of the wrong kind, is an error naming it and its
    line, as it is in Mitsuba."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    good = ('<boolean name="embree_use_robust_intersections" value="true"/>\n'
            '  <integer name="kd_max_depth" value="40"/><float name="kd_traversal_cost" value="15"/>\n'
            '  <shape type="sphere"/>\n')
    xml = tmp_path / "good.xml"
    xml.write_text(SCENE_HEAD + "  " + good + "</scene>")
    assert len(load_mitsuba(str(xml)).objects) == 1
    mi.load_file(str(xml))
    for bad, match in (('<boolean name="robust" value="true"/>', r"line 6: the scene has no property 'robust'"),
                       ('<string name="kd_clip" value="yes"/>', r"line 6: scene property 'kd_clip' must be a <boolean>"),
                       ('<integer name="kd_max_depth" value="4.5"/>', r"'kd_max_depth': '4.5' is not an integer")):
        xml = tmp_path / "bad.xml"
        xml.write_text(SCENE_HEAD + "  " + bad + "\n  <shape type=\"sphere\"/>\n</scene>")
        with pytest.raises(SceneError, match=match):
            load_mitsuba(str(xml))
    xml.write_text(SCENE_HEAD + '  <boolean name="robust" value="true"/>\n  <shape type="sphere"/>\n</scene>')
    with pytest.raises(Exception, match="robust"):
        mi.load_file(str(xml))


@pytest.mark.parametrize("bad,match", [
    ('<shape type="sphere"><point name="center" x="\x7f" y="0" z="0"/></shape>', r"line 6: <point x=.*not a list of numbers"),
    ('<emitter type="spot"><string name="cutoff_angle" value="wide"/></emitter>',
     r"line 6: <emitter type=\"spot\">: cannot be read \(ValueError"),
])
def test_a_property_of_the_wrong_kind_is_an_error_with_its_line(tmp_path, bad, match):
    """More of the fuzzer's findings: a point's coordinate that is no number, and a property a
    plugin reads as a number given as a string: a SceneError with the file and the line, never a
    traceback."""
    xml = tmp_path / "p.xml"
    xml.write_text(SCENE_HEAD + "  " + bad + "\n</scene>")
    with pytest.raises(SceneError, match=match):
        load_mitsuba(str(xml))


def test_a_transform_whose_determinant_overflows_is_refused(tmp_path):
    """The fuzzer's last finding: a scale of 1.8e308 is finite, its determinant is not, and the
    core's inverse then failed in the middle of a render; the scene format refuses it at load."""
    xml = tmp_path / "o.xml"
    xml.write_text(SCENE_HEAD + '  <shape type="rectangle"><transform name="to_world"><scale value="1.7e308"/>'
                                '</transform></shape>\n</scene>')
    with pytest.raises(SceneError, match=r"imported as objects\[0\]\.transform: is out of range"):
        load_mitsuba(str(xml))


CROP_XML = """<scene version="3.0.0">
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, -4, 1" target="0, 0, 0.5" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="48"/><integer name="height" value="32"/>
            <integer name="crop_offset_x" value="10"/><integer name="crop_offset_y" value="4"/>
            <integer name="crop_width" value="24"/><integer name="crop_height" value="20"/>
            {extra}<rfilter type="box"/>
        </film>
    </sensor>
    <shape type="sphere"><point name="center" x="0" y="0" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="3"/></transform><bsdf type="diffuse"/></shape>
    <emitter type="constant"><rgb name="radiance" value="1.0"/></emitter>
</scene>
"""


def test_a_films_crop_window_renders_the_window_mitsuba_renders(tmp_path):
    """hdrfilm's crop_offset / crop_width / crop_height (from a published scene: mitsuba-blender's
    film_hdrfilm_crop.xml) were ignored: the full film rendered.  Now the render is the crop, the
    same pixels as the full render's window, and Mitsuba renders the same (shape, means within 2 %
    at 256 spp)."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    xml = tmp_path / "crop.xml"
    xml.write_text(CROP_XML.format(extra=""))
    s = tracer.load_scene(str(xml))
    assert s.render.region == (10, 4, 34, 24)
    r = tracer.render(s, spp=256)
    full = tracer.render(s, spp=256, region=(0, 0, 48, 32))
    assert r.image.shape == (20, 24, 3) and np.array_equal(full.image[4:24, 10:34], r.image)
    ref = np.array(mi.render(mi.load_file(str(xml)), spp=256))[..., :3]
    assert ref.shape == r.image.shape and abs(r.image.mean() / ref.mean() - 1) < 0.02
    row_means = lambda a: a.mean((1, 2))         # the window's rows are the film's rows 4..23, not 0..19
    assert np.abs(row_means(r.image) - row_means(ref)).max() < 0.05


@pytest.mark.parametrize("extra, match", [
    ('<boolean name="high_quality_edges" value="false"/>', r"film 'hdrfilm' has no property 'high_quality_edges'"),
    ('<boolean name="sample_border" value="true"/>', r"hdrfilm sample_border = true .* not supported"),
    ('<integer name="crop_width" value="60"/>', r"the crop window .* does not lie in the 48 x 32 film")])
def test_a_film_property_we_would_ignore_is_refused_by_name(tmp_path, extra, match):
    """As Mitsuba 3 refuses an unreferenced property (a Mitsuba 2 scene's high_quality_edges), so
    do we, naming it and the line, instead of rendering a different image silently."""
    xml = tmp_path / "f.xml"
    xml.write_text(CROP_XML.format(extra=extra).replace('<integer name="crop_width" value="24"/>', "")
                   if "crop_width" in extra else CROP_XML.format(extra=extra))
    with pytest.raises(SceneError, match=r"f\.xml: line \d+: " + match):
        tracer.load_scene(str(xml))


def test_a_thinlens_sensor_renders_the_depth_of_field_mitsuba_renders(tmp_path):
    """Mitsuba's thinlens sensor (it was refused) as our thin-lens perspective camera: a sphere in focus
    and one far out of it render as Mitsuba renders them (row and column means within 3 %), and the
    converter writes the camera back as a thinlens."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    xml = tmp_path / "lens.xml"
    xml.write_text("""<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="thinlens">
        <float name="fov" value="35"/><float name="aperture_radius" value="0.15"/><float name="focus_distance" value="4"/>
        <transform name="to_world"><lookat origin="0, -4, 0.5" target="0, 0, 0.5" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="256"/></sampler>
        <film type="hdrfilm"><integer name="width" value="48"/><integer name="height" value="32"/><rfilter type="box"/></film>
    </sensor>
    <shape type="sphere"><point name="center" x="-0.6" y="0" z="0.5"/><float name="radius" value="0.3"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.2"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="0.3" y="-3" z="0.5"/><float name="radius" value="0.08"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.2, 0.9"/></bsdf></shape>
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
</scene>
""")
    s = tracer.load_scene(str(xml))
    assert (s.camera.aperture_radius, s.camera.focus_distance) == (0.15, 4.0)
    ref = np.array(mi.render(mi.load_file(str(xml)), spp=1024))[..., :3]
    ours = tracer.render(s, spp=1024).image
    for axis in (0, 1):
        np.testing.assert_allclose(ours.mean((axis, 2)), ref.mean((axis, 2)), rtol=0.03, atol=0.01)
    from validation.mitsuba.convert import to_mitsuba
    d = to_mitsuba(s, spp=4)
    sensor = next(v for v in d.values() if isinstance(v, dict) and v.get("type") in ("thinlens", "perspective"))
    assert sensor["type"] == "thinlens" and sensor["aperture_radius"] == 0.15 and sensor["focus_distance"] == 4.0


def test_hide_emitters_hides_the_environment_and_emitters_from_the_camera_as_mitsuba_does(tmp_path):
    """The path integrator's hide_emitters was ignored (mitsuba-tutorials' lego scene showed its
    environment where Mitsuba's image is black: 18x too bright).  Camera rays now collect no emission,
    the environment's nor an area emitter's seen directly, while the surfaces shade as before; both
    renderers agree (mean and rows), and the converter writes it back."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("scalar_rgb")
    xml = tmp_path / "hide.xml"
    xml.write_text("""<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="4"/><boolean name="hide_emitters" value="true"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, -4, 1" target="0, 0, 0.5" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="256"/></sampler>
        <film type="hdrfilm"><integer name="width" value="40"/><integer name="height" value="24"/><rfilter type="box"/></film>
    </sensor>
    <shape type="sphere"><point name="center" x="0" y="0" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.5, 0.3"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="0.4"/><rotate x="1" angle="90"/><translate x="1.2" z="0.6"/></transform>
        <emitter type="area"><rgb name="radiance" value="8"/></emitter></shape>
    <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
</scene>
""")
    s = tracer.load_scene(str(xml))
    assert s.render.hide_emitters
    ours = tracer.render(s, spp=512).image
    ref = np.array(mi.render(mi.load_file(str(xml)), spp=512))[..., :3]
    assert ours[0, 0].max() == 0 and ref[0, 0].max() == 0           # the sky: hidden in both
    assert abs(ours.mean() / ref.mean() - 1) < 0.02
    np.testing.assert_allclose(ours.mean((1, 2)), ref.mean((1, 2)), rtol=0.05, atol=3e-3)
    from validation.mitsuba.convert import to_mitsuba
    assert to_mitsuba(s, spp=4)["integrator"]["hide_emitters"] is True


def test_a_sheared_to_uv_is_refused_by_name(tmp_path):
    xml = tmp_path / "shear.xml"
    xml.write_text("""<scene version="3.0.0">
  <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
  <shape type="rectangle"><bsdf type="diffuse"><texture type="checkerboard" name="reflectance">
    <transform name="to_uv"><matrix value="1 0.5 0 0  0 1 0 0  0 0 1 0  0 0 0 1"/></transform></texture></bsdf></shape>
</scene>""")
    with pytest.raises(SceneError, match=r"shear.xml: line 3: to_uv with a shear is not supported"):
        load_mitsuba(str(xml))


@pytest.mark.parametrize("kind", ["bitmap", "checkerboard"])
@pytest.mark.parametrize("uv_map", sorted(TO_UV))
def test_the_converter_writes_a_textures_to_uv_back(tmp_path, kind, uv_map):
    """A texture read from Mitsuba (scaled or rotated to_uv) and written back by our converter
    evaluates as the original in Mitsuba at random uv in and out of [0, 1] (the round trip of
    the uv conventions: ours carries (u, 1 - v), the bitmap's and the checkerboard's differ)."""
    mi.set_variant("scalar_rgb")
    from validation.mitsuba.convert import texture
    rng = np.random.default_rng(5)
    import OpenImageIO as oiio
    out = oiio.ImageOutput.create(str(tmp_path / "t.exr"))
    out.open(str(tmp_path / "t.exr"), oiio.ImageSpec(7, 5, 3, oiio.FLOAT))
    out.write_image(rng.random((5, 7, 3)).astype(np.float32))
    out.close()
    body = (f'<string name="filename" value="{tmp_path / "t.exr"}"/><string name="filter_type" value="nearest"/>'
            if kind == "bitmap" else '<rgb name="color0" value="0.9, 0.1, 0.3"/>')
    tex = f'<texture type="{kind}" name="reflectance">{body}<transform name="to_uv">{TO_UV[uv_map]}</transform></texture>'
    xml = tmp_path / "t.xml"
    xml.write_text(f"""<scene version="3.0.0">
  <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
  <shape type="rectangle"><bsdf type="diffuse">{tex}</bsdf></shape>
</scene>""")
    ours = load_mitsuba(str(xml)).objects[0].material.reflectance
    back = mi.load_dict(texture(ours, "t"))
    orig = mi.load_string(tex.replace(' name="reflectance"', ' version="3.0.0"', 1))
    si = mi.SurfaceInteraction3f()
    for u, v in rng.uniform(-1.3, 2.2, (500, 2)):
        si.uv = mi.Point2f(u, v)
        assert np.allclose(np.array(back.eval(si)), np.array(orig.eval(si)), atol=2e-6), (u, v)
