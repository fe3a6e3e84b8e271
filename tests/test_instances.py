"""Object.instances: one object placed many times by an array of matrices (a Geometry Nodes
scatter exported as one record).  Each placement must render as the object with that placement
as its transform would, through the JSON file, the Mitsuba converter and the ray queries, and
bad matrices are refused by file, object and placement."""
import json

import numpy as np
import pytest

import tracer
from tracer.builtin_scenes import geometry as G
from tracer.scene import load_scene, save_scene
from tracer.scene import types as T
from tracer.scene.errors import SceneError
from tracer.scene.loader import validate_scene
from tracer.scene.pack import pack_scene

QUAD = G.quads([[(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)]])


def _placements(n=3, seed=1):
    """n rigid-plus-uniform-scale placements (spheres accept those), spread along x."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        a = rng.uniform(0, 2 * np.pi)
        R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
        M = np.eye(4)
        M[:3, :3] = R * rng.uniform(0.6, 1.3)
        M[:3, 3] = (-1.2 + 1.2 * k, rng.uniform(-0.3, 0.3), 0.0)
        out.append(M)
    return np.array(out)


SHAPES = {
    "mesh": lambda: T.Mesh(data=G.icosphere(1), smooth=True),
    "sphere": lambda: T.Sphere(center=(0.0, 0.0, 0.35), radius=0.3),
    "disk": lambda: T.Disk(radius=0.3),
    "cylinder": lambda: T.Cylinder(radius=0.2, height=0.5),
    "sdf": lambda: T.Sdf(root=T.SdBox(half_size=(0.2, 0.2, 0.2))),
}


def _scene(shape, instanced, emitter=None):
    """The shape placed three times over a floor, by one object with instances or by three objects;
    its own transform (a lift and a tilt) applied before each placement."""
    lift = np.eye(4)
    lift[2, 3] = 0.4
    if not isinstance(shape, T.Sphere):
        c, s = np.cos(0.3), np.sin(0.3)
        lift[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    P = _placements()
    mat = T.DiffuseMaterial(reflectance=(0.7, 0.4, 0.2))
    if instanced:
        objs = [T.Object(shape=shape, material=mat, emitter=emitter, transform=tuple(lift.ravel()),
                         instances=P.reshape(len(P), 16))]
    else:
        objs = [T.Object(shape=shape, material=mat, emitter=emitter, transform=tuple((W @ lift).ravel()))
                for W in P]
    floor = T.Object(shape=T.Mesh(data=QUAD, smooth=False), material=T.DiffuseMaterial())
    return T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 2.5), look_at=(0, 0, 0.3), fov=45),
                   objects=[floor] + objs, lights=[T.PointLight(position=(1, -1.5, 3), intensity=12.0)],
                   render=T.RenderSettings(integrator="path", max_depth=3))


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_instances_render_as_the_objects_they_stand_for(kind):
    """One object with three instances against three objects, each transform = instance x the
    object's transform: the C core's objects agree (to rounding: the placements are multiplied the
    same way, spheres' centres and radii formed in another order), the images agree, and the
    object AOV names the one object where the three objects are three."""
    shape = SHAPES[kind]()
    a, b = _scene(shape, False), _scene(shape, True)
    pa, pb = pack_scene(a), pack_scene(b)
    assert pa.objects.shape == pb.objects.shape == (4, pa.objects.shape[1])
    np.testing.assert_allclose(pb.objects, pa.objects, rtol=1e-12, atol=1e-12)
    assert pa.records is None and list(pb.records) == [0, 1, 1, 1]
    ra = tracer.render(tracer.compile_scene(a), width=48, height=36, spp=4, aovs=("object",))
    rb = tracer.render(tracer.compile_scene(b), width=48, height=36, spp=4, aovs=("object",))
    np.testing.assert_allclose(rb.image, ra.image, rtol=1e-5, atol=1e-6)
    oa, ob = ra.aovs["object"], rb.aovs["object"]
    assert set(np.unique(oa)) >= {0.0, 1.0, 2.0, 3.0}        # every placement is in view
    np.testing.assert_array_equal(ob, np.where(oa >= 1, 1.0, oa))


def test_instanced_emitters_light_as_the_objects_they_stand_for():
    """Emissive spheres placed by instances are three lights, as three emissive objects are."""
    e = T.AreaEmitter(radiance=(4.0, 4.0, 4.0))
    shape = SHAPES["sphere"]()
    a, b = _scene(shape, False, emitter=e), _scene(shape, True, emitter=e)
    ca, cb = tracer.compile_scene(a), tracer.compile_scene(b)
    assert ca.features["area_emitters"] == cb.features["area_emitters"] == 3
    ra = tracer.render(ca, width=40, height=30, spp=8)
    rb = tracer.render(cb, width=40, height=30, spp=8)
    np.testing.assert_allclose(rb.image, ra.image, rtol=1e-5, atol=1e-6)


def test_instances_survive_the_file_and_the_ray_queries(tmp_path):
    """Saved and loaded, the instances are a list of 16 numbers a matrix and render the same;
    intersect reports the object and which of its placements a ray met."""
    sc = _scene(SHAPES["mesh"](), True)
    path = tmp_path / "s.json"
    save_scene(sc, str(path))
    doc = json.loads(path.read_text())
    inst = doc["objects"][1]["instances"]
    assert len(inst) == 3 and all(len(m) == 16 for m in inst)
    back = load_scene(str(path))
    np.testing.assert_array_equal(np.asarray(back.objects[1].instances), sc.objects[1].instances)
    assert tracer.compile_scene(back).hash == tracer.compile_scene(sc).hash
    P = _placements()
    targets = P[:, :3, :3] @ [0.0, 0.0, 0.4] + P[:, :3, 3]   # each placement's centre (the lift, placed)
    o = np.tile([0.0, -6.0, 0.4], (3, 1))
    hits = tracer.intersect(back, o, targets - o)
    assert list(hits["object"]) == [1, 1, 1] and list(hits["instance"]) == [0, 1, 2]
    miss = tracer.intersect(back, np.array([[0.0, 0.0, 5.0]]), np.array([[0.0, 0.0, 1.0]]))
    assert miss["object"][0] == -1 and miss["instance"][0] == -1


def test_the_mitsuba_converter_places_each_instance():
    pytest.importorskip("mitsuba")
    from validation.mitsuba.convert import to_mitsuba
    d = to_mitsuba(_scene(SHAPES["sphere"](), True), spp=4, width=16, height=12)
    spheres = [v for k, v in d.items() if k.startswith("shape1_")]
    assert len(spheres) == 3
    P = _placements()
    for W, sh in zip(P, spheres):
        np.testing.assert_allclose(sh["center"], W[:3, :3] @ [0, 0, 0.35 + 0.4] + W[:3, 3], atol=1e-12)
        np.testing.assert_allclose(sh["radius"], 0.3 * np.cbrt(np.linalg.det(W[:3, :3])), rtol=1e-12)


def _doc(instances, shape=None):
    return {"format": "tracer-scene", "version": 1,
            "objects": [{"shape": shape or {"type": "sphere"}, "instances": instances}]}


def _load(tmp_path, doc):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    with pytest.raises(SceneError) as e:
        load_scene(str(p))
    return str(e.value)


EYE = list(np.eye(4).ravel())


@pytest.mark.parametrize("instances, where, says", [
    ([EYE, EYE[:15]], "objects[0].instances[1]", "must be a list of 16 numbers"),
    ([EYE, EYE[:12] + [0, 0, 1, 1]], "objects[0].instances[1]", "last row must be 0 0 0 1"),
    ([EYE, [0.0] * 15 + [1.0]], "objects[0].instances[1]", "singular"),
    ([EYE, EYE[:3] + [True] + EYE[4:]], "objects[0].instances[1][3]", "must be a number, got true"),
    ([EYE, EYE[:3] + [None] + EYE[4:]], "objects[0].instances[1][3]", "must be a number, got null"),
    ([EYE, EYE[:3] + ["1"] + EYE[4:]], "objects[0].instances[1][3]", "must be a number"),
    ([], "objects[0].instances", "at least one matrix"),
    ("x", "objects[0].instances", "must be a list of matrices"),
    ([EYE, [2.0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]], "objects[0].instances[1]",
     "sphere shapes accept only rotation, uniform scale and translation"),
])
def test_bad_instances_are_named_by_object_and_placement(tmp_path, instances, where, says):
    msg = _load(tmp_path, _doc(instances))
    assert f"bad.json: {where}: " in msg and says in msg, msg


def test_non_finite_and_huge_numbers_in_instances_are_refused(tmp_path):
    text = json.dumps(_doc([EYE, EYE])).replace("[1.0, 0.0", "[1e999, 0.0", 2)
    assert "objects[0].instances" in _load(tmp_path, text) and "finite" in _load(tmp_path, text)
    text = json.dumps(_doc([EYE, EYE]))
    k = text.index("[1.0", text.index("instances"))
    huge = text[:k + 1] + "1" + "0" * 400 + text[k + 4:]
    msg = _load(tmp_path, huge)
    assert "objects[0].instances[0][0]: must be finite" in msg, msg


def test_bad_instances_from_the_api_are_named():
    sc = _scene(SHAPES["mesh"](), True)
    sc.objects[1].instances = np.zeros((2, 3))
    with pytest.raises(SceneError, match=r"objects\[1\]\.instances: must be an array of shape"):
        validate_scene(sc)
    sc.objects[1].instances = np.array([np.eye(4).ravel(), np.full(16, np.nan)])
    with pytest.raises(SceneError, match=r"objects\[1\]\.instances\[1\]: must be finite"):
        validate_scene(sc)
