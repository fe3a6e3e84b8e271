"""The README's figures, generated from the committed JSON of the runs that measured them.

    python -m validation readme [--check]

Every block of README.md between `<!-- generated: NAME -->` and `<!-- end generated: NAME -->` is
rewritten from its source (BLOCKS: the validation's z-test table from docs/validation/summary.json,
the performance targets from docs/benchmarks/perf.json); --check only reports whether README.md is
what they generate (tests/test_docs_fresh.py runs the same check, so a figure typed into a block, or
a JSON changed without the README, fails the suite)."""
from __future__ import annotations

import argparse
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = os.path.join(ROOT, "README.md")

# what each validation scene is, in the README's words (validation/run.py names them)
SCENES = {
    "point-diffuse": "point light, diffuse sphere and floor",
    "spot-diffuse": "spot light, same objects",
    "materials": "diffuse, mirror, glass and rough gold spheres, sun and sky",
    "cornell-pbr": "Cornell box with an area emitter",
    "knot-mesh": "50k-triangle knot, smooth normals, rough metal",
    "envmap-spheres": "diffuse, rough metal and glass spheres under an image environment (rotated)",
    "coated-rough": "plastic, rough plastic, rough glass, Beckmann metal, a diffuse / rough-metal blend",
    "implicit-shapes": "an SDF (smooth union, CSG cut; sphere traced) and an fBm height field (marched), "
                       "tessellated for Mitsuba",
    "blender-cornell": "the Cornell box of `blender_scenes/cornell.blend`, through the add-on's exporter "
                       "(its light hidden from the camera)",
    "materials-whitted": "the materials scene through our `whitted`, against a Whitted integrator written for Mitsuba",
    "point-diffuse-whitted": "the point-light scene, whitted",
    "spot-diffuse-whitted": "the spot-light scene, whitted",
    "cornell-pbr-whitted": "the Cornell box, whitted (direct light on the walls)",
    "knot-mesh-whitted": "the knot, whitted (light sampling on the rough metal)",
    "envmap-spheres-whitted": "the image-environment spheres, whitted (recursion through the glass)",
}


def _load(rel: str):
    with open(os.path.join(ROOT, rel)) as f:
        return json.load(f)


def validation_table() -> str:
    rows = _load("docs/validation/summary.json")
    lines = ["| scene | integrator | pixel-channels passing | mean ratio (ours / Mitsuba) | result |",
             "|---|---|---:|---:|---|"]
    for r in rows:
        name = r["scene"]
        must_fail = "must fail" in name
        what = (SCENES[name.split(" (")[0]].split(",")[0] + " scene " + name[name.index("("):]
                if must_fail else SCENES.get(name, name))
        ok = (not r["passed"]) if must_fail else r["passed"]
        lines.append(f"| {what} | {r.get('integrator', 'path')} | {r['fraction_passing'] * 100:.2f} % | "
                     f"{r['mean_ratio']:.4f} | {'pass' if ok else '**FAIL**'}{' (rejected, as it must be)' if must_fail and ok else ''} |")
    return "\n".join(lines)


def performance_targets() -> str:
    doc = _load("docs/benchmarks/perf.json")
    v = doc["versions"]
    rows = doc["targets"]
    met = [r for r in rows if r["met"]]
    missed = [r for r in rows if r["met"] is False]
    from .bench_perf import targets_table
    lines = [f"From one run of `python -m validation bench perf` on {v['cpu']} ({v['cores']} cores, "
             f"{v.get('isa', 'unknown ISA')}): {len(met)} of {len(met) + len(missed)} targets met.", ""]
    return "\n".join(lines + targets_table(rows))


def mitsuba_suite() -> str:
    rows = _load("docs/validation/mitsuba-suite.json")
    passed = [r for r in rows if r["status"] == "pass"]
    trip = [r for r in rows if r.get("round_trip", {}).get("status") == "pass"]
    rest = [r["scene"] for r in rows if r["status"] != "pass"]
    return (f"**{len(passed)} of the {len(rows)} scenes pass**, and the round trip through our converter passes on "
            f"{len(trip)} of them" + (f"; not passing: {', '.join(rest)}." if rest else "."))


def mitsuba_wild() -> str:
    from .mitsuba_wild import summary_table
    return summary_table()


BLOCKS = {"validation-table": validation_table, "performance-targets": performance_targets,
          "mitsuba-suite": mitsuba_suite, "mitsuba-wild": mitsuba_wild}


def render(text: str) -> str:
    """text with every generated block replaced by what its source generates now."""
    def block(m: re.Match) -> str:
        name = m.group(1)
        if name not in BLOCKS:
            raise KeyError(f"README.md: no generator for block {name!r}")
        return f"<!-- generated: {name} -->\n{BLOCKS[name]()}\n<!-- end generated: {name} -->"
    return re.sub(r"<!-- generated: ([\w-]+) -->.*?<!-- end generated: \1 -->", block, text, flags=re.S)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation readme", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only report whether README.md is fresh")
    args = ap.parse_args(argv)
    with open(README) as f:
        text = f.read()
    new = render(text)
    if args.check:
        print("README.md is fresh" if new == text else "README.md is stale: run python -m validation readme")
        return 0 if new == text else 1
    if new != text:
        from tracer.atomic import atomic_write_text
        atomic_write_text(README, new)
    print("wrote README.md" if new != text else "README.md unchanged")
    return 0


if __name__ == "__main__":
    sys.exit(main())
