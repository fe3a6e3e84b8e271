"""The packed rows between Python and the C core have one definition (tracer/csrc/records.h):
the core exports it (tracer._core.RECORDS, ENUMS), pack.py writes by field name."""
import os
import re
import typing

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import records as R
from tracer.scene import types as T
from tracer.scene.pack import pack_camera, pack_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize("name", sorted(_core.RECORDS))
def test_fields_tile_the_row(name):
    """Every column of a row belongs to exactly one field, in order, with no gap."""
    rec = dict(_core.RECORDS[name])
    width = rec.pop("__width__")
    spans = sorted(rec.values())
    at = 0
    for col, n in spans:
        assert col == at and n >= 1, (name, col, at)
        at += n
    assert at == width


def test_every_record_has_a_reader_in_python():
    assert set(_core.RECORDS) == {"object", "material", "texture", "light", "background", "camera", "sdf",
                                  "heightfield", "node"}
    assert R.NODE.width == _core.RECORDS["node"]["__width__"]
    assert R.MATERIAL.width == _core.RECORDS["material"]["__width__"]
    assert R.MATERIAL.specular == slice(*(lambda c, n: (c, c + n))(*_core.RECORDS["material"]["specular"]))


def _literal_types(union) -> set[str]:
    out = set()
    for cls in typing.get_args(union):
        out |= set(typing.get_args(typing.get_type_hints(cls)["type"]))
    return out


@pytest.mark.parametrize("enum, union, wrappers", [
    ("material", T.Material, {"normalmap", "bumpmap", "mask"}),     # these copy the inner material's row
    ("shape", T.Shape, set()),
    ("light", T.Light, set()),
    ("background", T.Background, set()),
    ("camera", T.Camera, set()),
    ("texture", T.Texture, set()),
])
def test_every_scene_format_kind_has_a_core_value(enum, union, wrappers):
    """A kind the scene format accepts and the core does not know would pack as 0 (another kind)."""
    missing = _literal_types(union) - wrappers - set(R.ENUMS[enum])
    assert not missing, f"{enum}: the core has no value for {sorted(missing)}"


def test_pack_writes_no_column_by_number():
    """pack.py and the SDF settings address fields by name only: a magic column number would
    silently write into another field when records.h changes."""
    for rel in ("tracer/scene/pack.py", "tracer/scene/sdf_program.py"):
        src = open(os.path.join(ROOT, rel)).read()
        hits = re.findall(r"\b(?:row|r|bg)\[\d+(?::\d+)?\]", src)
        assert not hits, f"{rel}: {hits}"


def test_fields_land_where_the_core_reads_them():
    """Distinctive values written by name come back through the core's own readers: the camera
    row through camera_ray, a principled slot through the bsdf probe's material check."""
    cam = T.PerspectiveCamera(position=(1.0, 2.0, 3.0), look_at=(1.0, 2.0, 0.0), up=(0.0, 1.0, 0.0), fov=60)
    row = pack_camera(cam, 64, 64)
    assert np.array_equal(row[R.CAMERA.eye], [1.0, 2.0, 3.0])
    o, d, _ = _core.camera_ray(row, 0.0, 0.0, 0.5, 0.5)
    assert np.allclose(o, (1.0, 2.0, 3.0)) and np.allclose(d, (0.0, 0.0, -1.0), atol=1e-9)
    # a texture index out of range in the first principled slot is refused by the core: it reads
    # that slot where pack.py wrote it
    s = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.PrincipledMaterial(roughness=0.3))],
                camera=cam)
    p = pack_scene(s)
    p.materials[0][R.MATERIAL.principled.start] = len(p.textures) + 5
    with pytest.raises(ValueError, match="principled weight texture"):
        _core.scene(*p.args())


def test_a_scene_renders_through_named_fields():
    """The whole row set as the core reads it: a small scene's image is finite and lit."""
    from tracer.builtin_scenes import builtin
    r = tracer.render(builtin("cornell-pbr"), width=16, height=16, spp=2, threads=1)
    assert np.isfinite(r.image).all() and r.image[..., :3].mean() > 0.01


def test_every_material_light_and_shape_type_has_its_kind_registered():
    """The dispatch tables (bsdf.c, light.c, shape.c) register one kind per physically based
    material, per light and per shape of the scene format, under its own name; the classic Phong
    materials and the blend (composed from its two materials by bsdf.c) have none, nor does a
    number past the enum."""
    kinds = _core.kinds()
    composed = {"phong", "blinn_phong", "blend"}
    assert kinds["material"] == {v: k for k, v in _core.ENUMS["material"].items() if k not in composed}
    assert kinds["light"] == {v: k for k, v in _core.ENUMS["light"].items()}
    assert kinds["shape"] == {v: k for k, v in _core.ENUMS["shape"].items()}


def test_an_unknown_shape_type_is_refused_by_the_binding():
    """An object row whose type no shape kind registers is an error naming the object, not an
    object that no ray can hit."""
    packed = pack_scene(tracer.builtin("point"))
    packed.objects = packed.objects.copy()
    packed.objects[0, R.OBJECT.type] = max(_core.ENUMS["shape"].values()) + 1
    with pytest.raises(ValueError, match=r"objects\[0\]: unknown shape type"):
        _core.scene(*packed.args(), True, 0, True, True, 0)


def test_an_unknown_light_type_is_refused_by_the_binding():
    """A light row whose type no kind registers is an error naming the light, not a black light."""
    packed = pack_scene(tracer.builtin("point"))
    packed.lights = packed.lights.copy()
    packed.lights[0, R.LIGHT.type] = max(_core.ENUMS["light"].values()) + 1
    with pytest.raises(ValueError, match=r"lights\[0\]: unknown type"):
        _core.scene(*packed.args(), True, 0, True, True, 0)
