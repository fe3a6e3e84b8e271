"""Fuzz the scene loader (JSON and PLY) with atheris (coverage-guided, libFuzzer engine).

    python tools/fuzz_scene.py -max_total_time=300          # make fuzz
    python tools/fuzz_scene.py -runs=3000 -seed=1           # the short run in make test

Three kinds of input: raw bytes as a scene file, structured mutations of a valid scene
(every field replaced by random JSON values, so the validator's paths are exercised, and
scenes that validate are compiled and rendered at 4x4 by the C core), and raw bytes as a
PLY file.  The only acceptable outcome for bad input is SceneError (for a scene) or
PlyError (for a PLY file) with a message; anything else (another exception, a crash, a
hang past -timeout) is a finding.
"""
from __future__ import annotations

import copy
import json
import os
import sys
import tempfile

import atheris

with atheris.instrument_imports():
    import tracer
    from tracer.scene import PlyError, SceneError, load_scene, read_ply, scene_from_dict

TMP = tempfile.mkdtemp(prefix="tracer-fuzz-")
PLY = os.path.join(TMP, "m.ply")
SCENE = os.path.join(TMP, "s.json")
tracer.write_ply(PLY, tracer.TriangleMesh(positions=[(0, 0, 0), (1, 0, 0), (0, 1, 0)], faces=[(0, 1, 2)]))
with open(PLY, "rb") as f:
    GOOD_PLY = f.read()

BASE = {
    "format": "tracer-scene", "version": 1,
    "camera": {"type": "perspective", "position": [0, -4, 1], "look_at": [0, 0, 0], "fov": 40},
    "render": {"width": 4, "height": 4, "spp": 1, "max_depth": 3},
    "background": {"type": "sky"},
    "materials": {"m": {"color": [0.8, 0.2, 0.2], "specular": [0.5, 0.5, 0.5], "transmissivity": [0.2, 0.2, 0.2]}},
    "objects": [
        {"shape": {"type": "sphere", "radius": 0.5}, "material": "m"},
        {"shape": {"type": "plane"}, "material": {"color": {"type": "checker"}}},
        {"shape": {"type": "mesh", "file": "m.ply"}, "transform": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]},
        {"shape": {"type": "sdf", "root": {"type": "twist", "rate": 2,
                                           "child": {"type": "box", "half_size": [0.2, 0.2, 0.5]}}}},
        {"shape": {"type": "heightfield", "size": [2, 2], "function": "sines", "height": 0.1}},
    ],
    "lights": [{"type": "point", "position": [1, -1, 3]}, {"type": "rect", "samples": 2}],
}


def random_value(fdp: atheris.FuzzedDataProvider, depth: int = 0):
    k = fdp.ConsumeIntInRange(0, 8)
    if k == 0:
        return fdp.ConsumeFloat()
    if k == 1:
        return fdp.ConsumeIntInRange(-2**40, 2**40)
    if k == 2:
        return fdp.ConsumeUnicodeNoSurrogates(12)
    if k == 3:
        return fdp.ConsumeBool()
    if k == 4:
        return None
    if k == 5 and depth < 3:
        return [random_value(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 5))]
    if k == 6 and depth < 3:
        return {fdp.ConsumeUnicodeNoSurrogates(6): random_value(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 3))}
    if k == 7:
        return [fdp.ConsumeFloat() for _ in range(fdp.ConsumeIntInRange(0, 17))]
    return fdp.ConsumeRegularFloat()


def mutate(doc, fdp: atheris.FuzzedDataProvider) -> None:
    """Replace or delete a random entry somewhere in the document."""
    node = doc
    for _ in range(fdp.ConsumeIntInRange(0, 6)):
        if isinstance(node, dict) and node:
            key = list(node)[fdp.ConsumeIntInRange(0, len(node) - 1)]
            if isinstance(node[key], (dict, list)) and fdp.ConsumeBool():
                node = node[key]
                continue
            if fdp.ConsumeIntInRange(0, 5) == 0:
                del node[key]
            else:
                node[key] = random_value(fdp)
            return
        if isinstance(node, list) and node:
            i = fdp.ConsumeIntInRange(0, len(node) - 1)
            if isinstance(node[i], (dict, list)) and fdp.ConsumeBool():
                node = node[i]
                continue
            node[i] = random_value(fdp)
            return
        return


def test_one_input(data: bytes) -> None:
    fdp = atheris.FuzzedDataProvider(data)
    mode = fdp.ConsumeIntInRange(0, 2)
    if mode == 0:
        with open(SCENE, "wb") as f:
            f.write(fdp.ConsumeBytes(fdp.remaining_bytes()))
        try:
            load_scene(SCENE)
        except SceneError as e:
            assert str(e).startswith(SCENE), e
    elif mode == 1:
        doc = copy.deepcopy(BASE)
        for _ in range(fdp.ConsumeIntInRange(1, 4)):
            mutate(doc, fdp)
        try:
            scene = scene_from_dict(json.loads(json.dumps(doc)), "fuzz.json", TMP)
        except SceneError as e:
            assert str(e).startswith("fuzz.json"), e
            return
        except ValueError as e:   # json.dumps of NaN/inf floats: not a document anyone can write
            assert "Out of range float" in str(e) or "JSON" in str(e), e
            return
        r = tracer.render(scene, width=4, height=4, spp=1)
        assert r.image.shape == (4, 4, 3)
    else:
        raw = bytearray(GOOD_PLY)
        for _ in range(fdp.ConsumeIntInRange(0, 8)):
            if not raw:
                break
            op = fdp.ConsumeIntInRange(0, 2)
            pos = fdp.ConsumeIntInRange(0, len(raw) - 1)
            if op == 0:
                raw[pos] = fdp.ConsumeIntInRange(0, 255)
            elif op == 1:
                del raw[pos:]
            else:
                raw[pos:pos] = fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 16))
        if fdp.ConsumeBool():
            raw = bytearray(fdp.ConsumeBytes(fdp.remaining_bytes()))
        with open(PLY, "wb") as f:
            f.write(raw)
        try:
            m = read_ply(PLY)
            assert m.faces.dtype.kind == "u" and (len(m.faces) == 0 or int(m.faces.max()) < len(m.positions))
        except PlyError:
            pass
        with open(PLY, "wb") as f:
            f.write(GOOD_PLY)


def main() -> None:
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
