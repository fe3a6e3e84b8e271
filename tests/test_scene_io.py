"""The scene format: round trips, the schema, and a clear located error for every bad input."""
from __future__ import annotations

import copy
import json
import os

import jsonschema
import numpy as np
import pytest

import tracer
from tracer.scene import SceneError, load_scene, save_scene, scene_from_dict
from tracer.scene import schema as S
from tracer.scene import types as T
from tracer.builtin_scenes import geometry as G

GOOD = {
    "format": "tracer-scene", "version": 1,
    "camera": {"type": "perspective", "position": [0, -5, 1], "look_at": [0, 0, 0], "fov": 40},
    "materials": {"red": {"color": [0.8, 0.1, 0.1]}},
    "objects": [
        {"shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1}, "material": "red"},
        {"shape": {"type": "plane"}, "material": {"type": "phong", "ior": 1.5}},
        {"shape": {"type": "mesh", "file": "tri.ply"}},
        {"shape": {"type": "sphere"}, "material": {"ior": 1.3}},
    ],
    "lights": [{"type": "point", "position": [1, 1, 1]}],
}


@pytest.fixture
def scene_dir(tmp_path):
    tracer.write_ply(str(tmp_path / "tri.ply"), T.TriangleMesh(
        positions=np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0)], np.float32), faces=np.array([(0, 1, 2)], np.uint32)))
    return tmp_path


def write(d, data):
    p = d / "scene.json"
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return str(p)


def error_of(d, data) -> str:
    path = write(d, data)
    with pytest.raises(SceneError) as e:
        load_scene(path)
    msg = str(e.value)
    assert msg.startswith(path + ": "), msg   # every error names the file
    return msg[len(path) + 2:]


def mutate(fn):
    d = copy.deepcopy(GOOD)
    fn(d)
    return d


def test_good_scene_loads(scene_dir):
    s = load_scene(write(scene_dir, GOOD))
    assert len(s.objects) == 4 and s.objects[2].shape.data.faces.shape == (1, 3)
    assert s.name == "scene"
    r = tracer.render(s, width=8, height=8, spp=1)
    assert np.isfinite(r.image).all()


@pytest.mark.parametrize("fn,expect", [
    (lambda d: d["objects"][3]["material"].__setitem__("ior", 0.2), "objects[3].material.ior: must be >= 1, got 0.2"),
    (lambda d: d["objects"][0]["shape"].__setitem__("radius", -1), "objects[0].shape.radius: must be > 0, got -1"),
    (lambda d: d["objects"][0]["shape"].__setitem__("radius", "big"), "objects[0].shape.radius: must be a number, got the string 'big'"),
    (lambda d: d["objects"][0]["shape"].__setitem__("center", [0, 0]), "objects[0].shape.center: must be a list of 3 numbers, got a list of 2"),
    (lambda d: d["objects"][0]["shape"].__setitem__("colour", 1), "objects[0].shape.colour: unknown key"),
    (lambda d: d.__setitem__("extra", 1), "extra: unknown key"),
    (lambda d: d.setdefault("render", {}).update(width=32, height=16, region=[4, 2, 40, 10]),
     "render.region: must satisfy 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height for a 32x16 image, got [4, 2, 40, 10]"),
    (lambda d: d.setdefault("render", {}).update(color_management={"gamma": 0}),
     "render.color_management.gamma: must be > 0, got 0"),
    (lambda d: d["objects"][0]["shape"].__setitem__("type", "cube"), "objects[0].shape.type: must be one of 'sphere', 'plane', 'mesh', 'sdf', 'heightfield', 'disk', 'cylinder', 'facing_disk', got the string 'cube'"),
    (lambda d: d["objects"][0].pop("shape"), "objects[0].shape: missing (required)"),
    (lambda d: d["objects"][0].__setitem__("material", "blue"), "objects[0].material: no material named 'blue'"),
    (lambda d: d["materials"]["red"].__setitem__("color", [1, -0.5, 0]), "materials.red.color[1]: colour components must be >= 0"),
    (lambda d: d["camera"].__setitem__("fov", 180), "camera.fov: must be < 180, got 180"),
    (lambda d: d["camera"].__setitem__("up", [0, 0, 1]) or d["camera"].__setitem__("look_at", [0, -5, 0]), "camera.up: must not be parallel"),
    (lambda d: d["camera"].__setitem__("look_at", [0, -5, 1]), "camera.look_at: must differ from position"),
    (lambda d: d["lights"][0].__setitem__("type", "laser"), "lights[0].type: must be one of"),
    (lambda d: d["lights"].append({"type": "spot", "cutoff_angle": 10, "beam_width": 20}), "lights[1].beam_width: must be <= cutoff_angle"),
    (lambda d: d["lights"].append({"type": "directional", "direction": [0, 0, 0]}), "lights[1].direction: must not be the zero vector"),
    (lambda d: d.__setitem__("version", 2), "version: 2 is newer than this tracer supports"),
    (lambda d: d.__setitem__("format", "mitsuba"), "format: must be 'tracer-scene'"),
    (lambda d: d.setdefault("render", {}).__setitem__("spp", 1.5), "render.spp: must be an integer, got 1.5"),
    (lambda d: d.setdefault("render", {}).__setitem__("integrator", "magic"), "render.integrator: must be one of"),
    (lambda d: d.setdefault("render", {}).__setitem__("smooth", True), "render.smooth: unknown key"),
    (lambda d: d["objects"][0].__setitem__("transform", [1] * 15), "objects[0].transform: must be a list of 16 numbers"),
    (lambda d: d["objects"][0].__setitem__("transform", [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]), "objects[0].transform: sphere shapes accept only"),
    (lambda d: d["objects"][2].__setitem__("transform", [0] * 16), "objects[2].transform: last row must be 0 0 0 1"),
    (lambda d: d["objects"][2]["shape"].__setitem__("file", "missing.ply"), "objects[2].shape.file: missing.ply: file not found"),
    (lambda d: d["objects"][1]["material"].__setitem__("color", {"type": "image", "file": "none.png"}), "objects[1].material.color.file: none.png: file not found"),
    (lambda d: d["objects"].append(7), "objects[4]: must be an object, got 7"),
    (lambda d: d["objects"][0]["shape"].__setitem__("radius", True), "objects[0].shape.radius: must be a number, got true"),
])
def test_bad_field_errors_name_the_json_path(scene_dir, fn, expect):
    assert error_of(scene_dir, mutate(fn)).startswith(expect)


@pytest.mark.parametrize("text,expect", [
    ('{"format": "tracer-scene", "version": 1, "ambient": [NaN, 0, 0]}', "NaN is not valid JSON"),
    ('{"format": "tracer-scene", "version": 1, "ambient": [Infinity, 0, 0]}', "Infinity is not valid JSON"),
    ('{"format": "tracer-scene", "version": 1,', "invalid JSON at line 1"),
    ("[" * 100000 + "]" * 100000, "nested too deeply"),
    ("[1, 2]", "the document must be a JSON object"),
    ('{"format": "tracer-scene", "version": 1, "objects": [{"shape": {"type": "sphere", "radius": 1e400}}]}',
     "objects[0].shape.radius: must be finite, got inf"),
    ('{"format": "tracer-scene", "version": 1, "objects": [{"shape": {"type": "sphere", "radius": 1' + "0" * 400
     + '}}]}', "objects[0].shape.radius: must be finite, got an integer of 401 digits"),     # (crashed: OverflowError)
    ("", "invalid JSON at line 1 column 1"),
    ("\xff\xfe", "invalid JSON"),
])
def test_bad_json_is_reported(scene_dir, text, expect):
    assert expect in error_of(scene_dir, text)


def test_not_utf8_and_missing_file(tmp_path):
    p = tmp_path / "bad.json"
    p.write_bytes(b'{"a": "\xff"}')
    with pytest.raises(SceneError, match="not UTF-8"):
        load_scene(str(p))
    with pytest.raises(SceneError, match="nope.json: file not found"):
        load_scene(str(tmp_path / "nope.json"))
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(str(tmp_path))


@pytest.mark.parametrize("mangle,expect", [
    (lambda b: b[: len(b) - 5], "truncated"),
    (lambda b: b[:20], "not a PLY file"),
    (lambda b: b.replace(b"element vertex 3", b"element vertex 300000000"), "truncated"),
    (lambda b: b.replace(b"format binary_little_endian", b"format binary_middle_endian"), "unsupported format"),
    (lambda b: b"", "not a PLY file"),
])
def test_bad_ply_is_reported(scene_dir, mangle, expect):
    p = scene_dir / "tri.ply"
    p.write_bytes(mangle(p.read_bytes()))
    msg = error_of(scene_dir, GOOD)
    assert msg.startswith("objects[2].shape.file: tri.ply: ") and expect in msg, msg


def test_ply_index_out_of_range_and_nan(scene_dir):
    p = scene_dir / "tri.ply"
    p.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    assert "face 0 refers to vertex 7 but the mesh has 3 vertices" in error_of(scene_dir, GOOD)
    p.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")
    assert "vertex 1 has a non-finite coordinate" in error_of(scene_dir, GOOD)


def test_a_file_name_no_file_can_have_is_named():
    """A mesh path with a NUL byte in it (the fuzzer's find: open() raised ValueError through the
    loader) is a SceneError naming the field, as a missing file is."""
    doc = {"format": "tracer-scene", "version": 1, "objects": [{"shape": {"type": "mesh", "file": "m\0.ply"}}]}
    with pytest.raises(SceneError, match=r"objects\[0\]\.shape\.file: m.\.ply: cannot open"):
        scene_from_dict(doc, "x.json", ".")


def test_api_scene_is_validated():
    s = T.Scene(objects=[T.Object(shape=T.Sphere(radius=-2.0))])
    with pytest.raises(SceneError, match=r"objects\[0\]\.shape\.radius: must be > 0"):
        tracer.render(s, width=4, height=4, spp=1)
    bad_mesh = T.TriangleMesh(positions=np.zeros((3, 3), np.float32), faces=np.array([(0, 1, 5)], np.uint32))
    with pytest.raises(SceneError, match="refers to vertex 5"):
        tracer.compile_scene(T.Scene(objects=[T.Object(shape=T.Mesh(data=bad_mesh))]))


@pytest.mark.parametrize("name", [n for n, _ in tracer.builtin_names() if n != "knot-1m"])
def test_builtin_scenes_round_trip_and_match_the_schema(tmp_path, name):
    s = tracer.builtin(name)
    path = str(tmp_path / f"{name}.json")
    save_scene(s, path)
    doc = json.load(open(path))
    jsonschema.validate(doc, S.json_schema())
    back = load_scene(path)
    a = tracer.render(s, width=24, height=16, spp=2)
    b = tracer.render(back, width=24, height=16, spp=2)
    assert np.array_equal(a.image, b.image), name
    assert a.scene_hash == b.scene_hash


def test_schema_rejects_what_the_loader_rejects():
    bad = mutate(lambda d: d["objects"][0]["shape"].__setitem__("radius", -1))
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, S.json_schema())


def test_committed_schema_and_reference_page_are_current():
    assert S.main(["--check"]) == 0, "run: python -m tracer.scene.schema --write"


def test_save_is_atomic_and_keeps_meshes_shared(tmp_path):
    mesh = G.icosphere(1)
    s = T.Scene(objects=[T.Object(name="a", shape=T.Mesh(data=mesh)), T.Object(name="b", shape=T.Mesh(data=mesh))])
    path = tmp_path / "inst.json"
    save_scene(s, str(path))
    doc = json.load(open(path))
    assert doc["objects"][0]["shape"]["file"] == doc["objects"][1]["shape"]["file"]
    back = load_scene(str(path))
    assert back.objects[0].shape.data is back.objects[1].shape.data   # one mesh, two instances
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".tmp")]


def test_the_format_layer_works_without_the_c_core(tmp_path):
    """Where the C core cannot load (another Python, as in some Blender builds) the scene format,
    the built-in scenes and saving still work, and rendering says why it cannot."""
    import subprocess
    import sys
    code = f"""
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name == "tracer._core":
            raise ImportError("blocked for the test")
sys.meta_path.insert(0, Block())
import tracer
assert tracer.CORE_ERROR is not None
s = tracer.builtin("cornell")
tracer.save_scene(s, {str(tmp_path / 'c.json')!r})
assert len(tracer.load_scene({str(tmp_path / 'c.json')!r}).objects) == len(s.objects)
try:
    tracer.render(s)
except ImportError as e:
    print("refused:", e)
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "refused: tracer's C core cannot be imported" in p.stdout and "blocked for the test" in p.stdout


def test_affine_inverse_matches_the_lu_solve_and_rejects_singular_matrices():
    """tracer.scene.affine's closed-form inverses (used instead of numpy.linalg.inv, whose
    OpenBLAS threads spin after each call) agree with numpy's LU inverse on rotations, shears,
    scales from 1e-6 to 1e6 and mirrors, and refuse a singular matrix."""
    from tracer.scene.affine import SingularTransform, affine_inverse, affine_inverses, inverse3
    rng = np.random.default_rng(5)
    for k in range(200):
        A = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-6, 6)
        if np.linalg.cond(A) > 1e6:
            continue
        M = np.eye(4)
        M[:3, :3], M[:3, 3] = A, rng.normal(size=3) * 100
        inv = affine_inverse(M)
        np.testing.assert_allclose(inv, np.linalg.inv(M), rtol=1e-9, atol=1e-12 * np.abs(np.linalg.inv(M)).max())
        np.testing.assert_allclose(inv @ M, np.eye(4), atol=1e-12 * np.abs(inv).max() * np.abs(M).max())
        assert (inv[3] == [0, 0, 0, 1]).all()
    np.testing.assert_array_equal(inverse3(np.diag([2.0, 4.0, -0.5])), np.diag([0.5, 0.25, -2.0]))
    for bad in (np.zeros((3, 3)), np.array([[1.0, 2, 3], [2, 4, 6], [0, 0, 1]]), np.full((3, 3), np.inf)):
        with pytest.raises(ValueError, match="singular"):
            inverse3(bad)
        M = np.eye(4)
        M[:3, :3] = bad
        with pytest.raises(SingularTransform, match="singular") as e:
            affine_inverses(np.stack([np.eye(4), np.eye(4) * 2, M, np.eye(4)]))
        assert e.value.index == 2
    # the batched form (pack_scene's, for every placed shape at once) is the one-at-a-time form
    Ms = np.tile(np.eye(4), (50, 1, 1))
    Ms[:, :3, :] = rng.normal(size=(50, 3, 4)) * 3
    for M, inv in zip(Ms, affine_inverses(Ms)):
        np.testing.assert_allclose(inv, np.linalg.inv(M), rtol=1e-9, atol=1e-12 * np.abs(np.linalg.inv(M)).max())


def test_compiling_a_scene_leaves_no_blas_threads_spinning():
    """numpy.linalg.inv on a 4x4 matrix wakes OpenBLAS's thread pool, whose threads then spin for
    about 0.1 s, a core taken from the render that follows (a tenth of a short render on two
    cores); compile_scene uses closed-form inverses instead.  Measured as CPU time burnt while the
    process sleeps; skipped where numpy's BLAS does not spin (nothing to guard against)."""
    import time

    def cpu_while_sleeping():
        t0 = time.process_time()
        time.sleep(0.3)
        return time.process_time() - t0

    np.linalg.inv(np.eye(4) * 2.0)
    if cpu_while_sleeping() < 0.03:
        pytest.skip("this numpy's BLAS does not spin after a small inverse")
    time.sleep(0.3)
    for name in ("cornell-pbr", "materials", "card", "terrain"):
        tracer.compile_scene(tracer.builtin(name))
        assert cpu_while_sleeping() < 0.03, name


def test_every_object_field_is_shared_or_checked_at_a_glance():
    """validate_scene's quick path for instances (loader._plainly_valid) covers an Object's own
    fields by name, and is skipped, silently slow, when a new field is neither among them nor
    among the parts instances share (adding `interior` once cost 10,000 instances' build 0.08 s ->
    0.34 s): every field must be one or the other."""
    from dataclasses import fields
    from tracer.scene import loader
    names = {f.name for f in fields(T.Object) if not f.metadata.get("api_only")}
    assert names == loader._OWN_FIELDS | loader._SHARED_FIELDS, names


def test_instances_sharing_their_parts_are_each_checked():
    """validate_scene checks the parts instances share once (10,000 Geometry Nodes instances took
    12 s), but each instance's own fields still: a bad transform or name on the third instance of
    a shared mesh is reported at objects[2], and a bad shared part at the first object using it."""
    from tracer.scene.loader import SceneError, validate_scene
    mesh = T.Mesh(data=T.TriangleMesh(positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32),
                                      faces=np.array([[0, 1, 2]], np.uint32)))
    mat = T.DiffuseMaterial()
    ok = [T.Object(shape=mesh, material=mat, transform=tuple(np.eye(4).ravel())) for _ in range(3)]
    validate_scene(T.Scene(objects=ok))
    bad = list(ok)
    bad[2] = T.Object(shape=mesh, material=mat, transform=tuple([float("nan")] + list(np.eye(4).ravel()[1:])))
    with pytest.raises(SceneError, match=r"objects\[2\]\.transform"):
        validate_scene(T.Scene(objects=bad))
    bad[2] = T.Object(shape=mesh, material=mat, name=7, transform=tuple(np.eye(4).ravel()))
    with pytest.raises(SceneError, match=r"objects\[2\]\.name"):
        validate_scene(T.Scene(objects=bad))
    worse = T.RoughConductorMaterial(alpha=-1.0)
    bad = [T.Object(shape=mesh, material=mat), T.Object(shape=mesh, material=worse), T.Object(shape=mesh, material=worse)]
    with pytest.raises(SceneError, match=r"objects\[1\]\.material"):
        validate_scene(T.Scene(objects=bad))
