"""A mutation pass over the C core's numeric hot spots: apply one small wrong edit at a time (an offset
without its error bound, a pdf off by a factor, a MIS weight that double counts, a Fresnel term with its
cosines swapped, ...), rebuild the core, run the fast tests, and report which edits no test caught
(the survivors).  A survivor is a place the tests do not guard.

    .venv/bin/python tools/mutants.py [--only SUBSTRING] [--tests "tests/test_a.py tests/test_b.py"]
                                      [--json out/mutants.json]

Each mutant runs in a scratch copy of the working tree (git worktree of HEAD plus the working tree's
changes to tracked files), so the checkout is never edited.  About a minute per mutant here (a build,
then the tests until the first failure)."""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# the fast tests that guard the numerics (stress in its quick mode runs inside tests/test_stress.py)
TESTS = ("tests/test_acne.py tests/test_stress.py tests/test_light_sampling.py tests/test_pbr.py "
         "tests/test_optics.py tests/test_shapes.py tests/test_materials.py tests/test_whitted.py "
         "tests/test_render.py tests/test_envmap.py tests/test_samplers.py")


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str     # relative to the repository root
    old: str      # must occur exactly once
    new: str


MUTANTS = (
    Mutant("offset without the hit's error bound (4 err)", "tracer/csrc/core.h",
           "tr_fmax(TR_OFFSET_ABS + TR_OFFSET_REL * v3_max_abs(p), 4.0 * err)",
           "tr_fmax(TR_OFFSET_ABS + TR_OFFSET_REL * v3_max_abs(p), 0.0 * err)"),
    Mutant("offset without its floor relative to |p|", "tracer/csrc/core.h",
           "#define TR_OFFSET_REL 1e-14", "#define TR_OFFSET_REL 0.0"),
    Mutant("offset to the wrong side of the surface", "tracer/csrc/core.h",
           "return v3_dot(ng, dir) >= 0.0 ? v3_madd(p, ng, eps) : v3_madd(p, ng, -eps);",
           "return v3_dot(ng, dir) >= 0.0 ? v3_madd(p, ng, -eps) : v3_madd(p, ng, eps);"),
    Mutant("Möller–Trumbore: an absolute epsilon on the determinant", "tracer/csrc/shapes/triangle.h",
           "    if (det == 0.0) return 0;\n    double inv = 1.0 / det;",
           "    if (fabs(det) < 1e-6) return 0;\n    double inv = 1.0 / det;"),
    Mutant("MIS: balance heuristic's weights doubled (double counting)", "tracer/csrc/integrators/path.c",
           "return a + b > 0.0 ? a / (a + b) : 0.0;", "return a + b > 0.0 ? 2.0 * a / (a + b) : 0.0;"),
    Mutant("MIS: weight 1 for every strategy", "tracer/csrc/integrators/path.c",
           "return a + b > 0.0 ? a / (a + b) : 0.0;", "return a + b > 0.0 ? 1.0 : 0.0;"),
    Mutant("Lambertian pdf off by 10 %", "tracer/csrc/materials/diffuse.c",
           "return (f->lo.z > 0.0 && li.z > 0.0) ? li.z * TR_INV_PI : 0.0;",
           "return (f->lo.z > 0.0 && li.z > 0.0) ? 1.1 * li.z * TR_INV_PI : 0.0;"),
    Mutant("sphere light: cone pdf off by 10 %", "tracer/csrc/lights/emitter.c",
           "*pdf = 1.0 / (2.0 * TR_PI * omc);", "*pdf = 1.1 / (2.0 * TR_PI * omc);"),
    Mutant("Russian roulette without its 1/q", "tracer/csrc/integrators/path.c",
           "beta = v3_scale(beta, 1.0 / q);", "beta = v3_scale(beta, 1.0);"),
    Mutant("dielectric Fresnel: rp with its cosines swapped", "tracer/csrc/material.h",
           "double rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);",
           "double rp = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);"),
    Mutant("dielectric Fresnel: eta inverted", "tracer/csrc/material.h",
           "    double eta = n1 / n2;\n    double sin_t2", "    double eta = n2 / n1;\n    double sin_t2"),
    Mutant("GGX D off by 10 %", "tracer/csrc/materials/microfacet.c",
           "return 1.0 / (TR_PI * au * av * t * t);", "return 1.1 / (TR_PI * au * av * t * t);"),
    Mutant("spherical-triangle sampling: pdf off by 10 %", "tracer/csrc/lights/emitter.c",
           "cone_pdf = 1.0 / solid;", "cone_pdf = 1.1 / solid;"),
    Mutant("environment map: its pdf without the sin theta of the map's rows", "tracer/csrc/background.c",
           "return (row[i + 1] - row[i]) / bg->row_cdf[h] * (double)w * (double)h / (2.0 * TR_PI * TR_PI * st);",
           "return (row[i + 1] - row[i]) / bg->row_cdf[h] * (double)w * (double)h / (2.0 * TR_PI * TR_PI);"),
    Mutant("area light: the area pdf's cosine left out", "tracer/csrc/lights/emitter.c",
           "out->pdf = cone ? cone_pdf : d2 / (cos_l * e->area);", "out->pdf = cone ? cone_pdf : d2 / e->area;"),
)


def _scratch_tree(dest: str) -> None:
    """HEAD checked out at dest, with the working tree's edits to tracked files and its untracked,
    unignored files on top (so a mutant runs against what is being worked on)."""
    subprocess.run(["git", "worktree", "add", "--detach", "-q", dest, "HEAD"], cwd=ROOT, check=True)
    diff = subprocess.run(["git", "diff", "HEAD", "--binary"], cwd=ROOT, check=True, capture_output=True).stdout
    if diff:
        subprocess.run(["git", "apply", "--whitespace=nowarn"], cwd=dest, input=diff, check=True)
    untracked = subprocess.run(["git", "ls-files", "--others", "--exclude-standard", "-z"], cwd=ROOT, check=True,
                               capture_output=True).stdout.decode().split("\0")
    for rel in filter(None, untracked):
        os.makedirs(os.path.dirname(os.path.join(dest, rel)) or dest, exist_ok=True)
        shutil.copy2(os.path.join(ROOT, rel), os.path.join(dest, rel))


def _build(tree: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--inplace"], cwd=tree,
                          capture_output=True, text=True)


def _tests(tree: str, tests: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=tree)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-m", "not slow", "-p", "no:cacheprovider",
                           *tests.split()], cwd=tree, env=env, capture_output=True, text=True)


def _first_failure(out: str) -> str:
    for line in out.splitlines():
        if line.startswith("FAILED") or line.startswith("ERROR"):
            return line[:200]
    return out.strip().splitlines()[-1][:200] if out.strip() else ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="run the mutants whose name contains one of these (comma-separated)")
    ap.add_argument("--tests", default=TESTS, help="the test files to run against each mutant")
    ap.add_argument("--json", default=os.path.join(ROOT, "out", "mutants.json"))
    args = ap.parse_args(argv)
    chosen = [m for m in MUTANTS if any(k in m.name for k in args.only.split(","))]
    tmp = tempfile.mkdtemp(prefix="mutants-")
    tree = os.path.join(tmp, "tree")
    results = []
    try:
        _scratch_tree(tree)
        shared = os.path.join(os.path.dirname(ROOT), "shared")  # ../shared, which some tests read
        if os.path.isdir(shared):
            os.symlink(shared, os.path.join(tmp, "shared"))
        base = _build(tree)
        if base.returncode != 0:
            print(base.stderr[-2000:])
            return 2
        clean = _tests(tree, args.tests)
        if clean.returncode != 0:  # the tests must pass unmutated, or every mutant "dies"
            print("the unmutated tree fails its tests:", _first_failure(clean.stdout))
            return 2
        for m in chosen:
            path = os.path.join(tree, m.path)
            with open(path, encoding="utf-8") as f:
                src = f.read()
            if src.count(m.old) != 1:
                raise SystemExit(f"mutant {m.name!r}: {m.path} holds its text {src.count(m.old)} times, not once")
            t0 = time.perf_counter()
            try:
                with open(path, "w", encoding="utf-8") as f:
                    f.write(src.replace(m.old, m.new))
                b = _build(tree)
                if b.returncode != 0:
                    verdict, why = "does not build", b.stderr.strip().splitlines()[-1][:200]
                else:
                    r = _tests(tree, args.tests)
                    verdict = "killed" if r.returncode != 0 else "survived"
                    why = _first_failure(r.stdout) if r.returncode != 0 else ""
            finally:
                with open(path, "w", encoding="utf-8") as f:
                    f.write(src)
            results.append({"mutant": m.name, "file": m.path, "verdict": verdict, "by": why,
                            "seconds": round(time.perf_counter() - t0, 1)})
            print(f"{verdict:9s} {m.name}  ({m.path}){'  <- ' + why if why else ''}", flush=True)
        _build(tree)
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", tree], cwd=ROOT, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w", encoding="utf-8") as f:
        json.dump({"tests": args.tests, "mutants": results}, f, indent=1)
    survivors = [r for r in results if r["verdict"] == "survived"]
    print(f"{len(results) - len(survivors)} of {len(results)} mutants killed; survivors: "
          + (", ".join(r["mutant"] for r in survivors) or "none"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
