"""Fuzz the Mitsuba XML importer (tracer/scene/mitsuba_xml.py) with atheris.

    python tools/fuzz_mitsuba.py -max_total_time=600        # ten minutes, as the Mitsuba issue asks
    python tools/fuzz_mitsuba.py -runs=2000 -seed=1         # the short run in make test

Two kinds of input: raw bytes as a scene file, and structured mutations of a valid scene that
uses every part of the importer's path the fuzzer can reach without files (defaults and `$name`
substitution, an include, forward references, nested and top-level BSDFs, textures, an area
emitter by reference, transforms of every kind, rfilters, samplers): an attribute's value
replaced by random text or numbers, an element dropped, duplicated or moved, a reference renamed,
a huge count.  Scenes that load are rendered at 4x4 with 1 spp.  The only acceptable outcome for
bad input is a SceneError naming the file; anything else (another exception, a crash, a hang past
-timeout) is a finding.
"""
from __future__ import annotations

import copy
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET

import atheris

with atheris.instrument_imports():
    import tracer
    from tracer.scene import SceneError
    from tracer.scene.mitsuba_xml import load_mitsuba

TMP = tempfile.mkdtemp(prefix="tracer-fuzz-xml-")
SCENE = os.path.join(TMP, "s.xml")
INCLUDED = os.path.join(TMP, "inc.xml")
with open(INCLUDED, "w") as f:
    f.write('<scene version="3.0.0"><bsdf type="diffuse" id="inc"><rgb name="reflectance" value="0.3"/></bsdf></scene>')

BASE = """<scene version="3.0.0">
  <default name="spp" value="1"/>
  <default name="res" value="4"/>
  <integrator type="path"><integer name="max_depth" value="3"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,-4,1" target="0,0,0" up="0,0,1"/></transform>
    <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
    <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/>
      <rfilter type="gaussian"><float name="stddev" value="0.5"/></rfilter></film>
  </sensor>
  <shape type="sphere"><float name="radius" value="0.5"/><ref id="lamp"/><ref id="grey"/></shape>
  <shape type="rectangle">
    <transform name="to_world"><scale value="3"/><rotate x="1" angle="10"/><translate z="-0.5"/></transform>
    <bsdf type="twosided"><bsdf type="plastic"><float name="int_ior" value="1.4"/>
      <texture type="checkerboard" name="diffuse_reflectance"/></bsdf></bsdf>
  </shape>
  <shape type="cube"><transform name="to_world"><matrix value="0.2 0 0 1  0 0.2 0 0  0 0 0.2 0  0 0 0 1"/></transform>
    <ref id="inc"/></shape>
  <emitter type="area" id="lamp"><rgb name="radiance" value="2"/></emitter>
  <bsdf type="blendbsdf" id="grey"><float name="weight" value="0.3"/>
    <bsdf type="diffuse"/><bsdf type="roughconductor"><string name="material" value="Au"/></bsdf></bsdf>
  <emitter type="point"><point name="position" x="1" y="-1" z="3"/><rgb name="intensity" value="5"/></emitter>
  <emitter type="constant"><rgb name="radiance" value="0.1"/></emitter>
  <include filename="inc.xml"/>
</scene>
"""

WORDS = ["0", "1", "-1", "1e30", "-1e-30", "nan", "inf", "", "$spp", "$nope", "0,0,1", "1 2", "a", "4294967296",
         "lamp", "grey", "inc", "inc.xml", "s.xml", "box", "gaussian", "area", "diffuse", "true", "1e6"]


def random_text(fdp: atheris.FuzzedDataProvider) -> str:
    k = fdp.ConsumeIntInRange(0, 3)
    if k == 0:
        return WORDS[fdp.ConsumeIntInRange(0, len(WORDS) - 1)]
    if k == 1:
        return repr(fdp.ConsumeFloat())
    if k == 2:
        return str(fdp.ConsumeIntInRange(-2**40, 2**40))
    return fdp.ConsumeUnicodeNoSurrogates(10)


def mutate(root: ET.Element, fdp: atheris.FuzzedDataProvider) -> None:
    elements = list(root.iter())
    el = elements[fdp.ConsumeIntInRange(0, len(elements) - 1)]
    parents = {c: p for p in root.iter() for c in p}
    op = fdp.ConsumeIntInRange(0, 4)
    if op == 0 and el.attrib:                      # an attribute's value
        key = list(el.attrib)[fdp.ConsumeIntInRange(0, len(el.attrib) - 1)]
        el.set(key, random_text(fdp))
    elif op == 1 and el in parents:                # drop an element
        parents[el].remove(el)
    elif op == 2 and el in parents:                # duplicate one (ids twice, two films, ...)
        parents[el].append(copy.deepcopy(el))
    elif op == 3 and el in parents:                # move one to the top level, or into another
        parents[el].remove(el)
        target = elements[fdp.ConsumeIntInRange(0, len(elements) - 1)]
        (target if target is not el and fdp.ConsumeBool() else root).append(el)
    else:                                          # a new attribute (its name a valid XML name:
        name = re.sub(r"[^A-Za-z_]", "", random_text(fdp))[:8] or "x"   # ElementTree cannot write others)
        el.set(name, random_text(fdp))


def test_one_input(data: bytes) -> None:
    fdp = atheris.FuzzedDataProvider(data)
    if fdp.ConsumeIntInRange(0, 3) == 0:
        text = fdp.ConsumeBytes(fdp.remaining_bytes())
    else:
        root = ET.fromstring(BASE)
        for _ in range(fdp.ConsumeIntInRange(1, 4)):
            mutate(root, fdp)
        text = ET.tostring(root)
    with open(SCENE, "wb") as f:
        f.write(text)
    try:
        scene = load_mitsuba(SCENE)
    except SceneError as e:
        assert str(e).startswith(SCENE) or str(e).startswith(INCLUDED), e
        return
    try:
        tracer.render(scene, width=4, height=4, spp=1, max_depth=3, threads=1)
    except ValueError as e:             # a scene that loads but that the path integrator or the build refuses
        assert "path integrator" in str(e) or "must be" in str(e) or "cannot emit" in str(e), e


def main() -> None:
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
