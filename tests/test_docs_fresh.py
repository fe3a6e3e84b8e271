"""The benchmark documents are what their JSON says: each generated Markdown table equals its
generator's output for the JSON the same run wrote, so a figure typed or edited by hand in a
docs/benchmarks/*.md, docs/benchmarks.md, docs/addon.md or docs/robustness.md (or a JSON changed without its table) fails here."""
from __future__ import annotations

import json
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(ROOT, "docs", "benchmarks")


def _estimator(doc):
    from validation.bench_estimator import _markdown
    return _markdown(doc)


def _estimator_mitsuba(doc):
    from validation.bench_estimator_mitsuba import _markdown
    return _markdown(doc)


def _denoise(doc):
    from validation.bench_denoise import _markdown
    return _markdown(doc)


def _adaptive(doc):
    from validation.bench_adaptive import markdown
    return markdown(doc)


def _cluster(doc):
    from validation.bench_cluster import markdown
    return markdown(doc["measured"], doc["model"], doc["measured"].get("quick", False))


def _marching(doc):
    from validation.bench_marching import markdown
    return markdown(doc, False)


def _addon(doc):
    from validation.addon_gallery import markdown
    return markdown(doc)


def _blender_export(doc):
    from validation.bench_blender_export import markdown
    return markdown(doc)


def _rays(doc):
    from validation.bench_rays import markdown
    return markdown(doc)


def _threads(doc):
    from validation.bench_threads import markdown
    return markdown(doc)


def _skips(doc):
    from validation.bench_skips import markdown
    return markdown(doc)


def _render(doc):
    from validation.bench_render import markdown
    return markdown(doc)


DOCS = {"render": _render, "rays": _rays, "threads": _threads, "skips": _skips, "blender_export": _blender_export, "estimator": _estimator, "estimator-mitsuba": _estimator_mitsuba, "denoise": _denoise,
        "adaptive": _adaptive, "cluster": _cluster, "marching": _marching}


def test_the_robustness_page_is_its_json():
    from validation.stress import doc_markdown
    with open(os.path.join(ROOT, "docs", "robustness.json")) as f:
        data = json.load(f)
    with open(os.path.join(ROOT, "docs", "robustness.md")) as f:
        md = f.read()
    assert doc_markdown(data) == md, "docs/robustness.md is not what docs/robustness.json generates"
    assert not data["quick"] and data["failed"] == 0, "docs/robustness.md must come from a full run that passed"


def test_the_benchmarks_page_is_its_json():
    # docs/benchmarks.md: the targets' rows judged again from the detail JSON equal perf.json's, and the
    # page is what perf.json (versions and machine of its run, the profile) and the detail JSON generate
    from validation.bench_perf import markdown, targets
    with open(os.path.join(BENCH, "perf.json")) as f:
        doc = json.load(f)
    with open(os.path.join(ROOT, "docs", "benchmarks.md")) as f:
        md = f.read()
    assert targets(BENCH) == doc["targets"], "docs/benchmarks/perf.json's targets are not its detail JSON's"
    assert markdown(doc, BENCH, "benchmarks") == md, "docs/benchmarks.md is not what its JSON generates"


@pytest.mark.parametrize("name", sorted(DOCS) + ["addon"])
def test_a_benchmark_table_is_its_json(name):
    folder = os.path.join(ROOT, "docs") if name == "addon" else BENCH       # docs/addon.md: the add-on gallery
    with open(os.path.join(folder, f"{name}.json")) as f:
        doc = json.load(f)
    with open(os.path.join(folder, f"{name}.md")) as f:
        md = f.read()
    render = _addon if name == "addon" else DOCS[name]
    assert render(doc) == md, f"{os.path.relpath(folder, ROOT)}/{name}.md is not what its JSON generates"


def test_the_readme_figures_are_their_json():
    # README.md's generated blocks (the validation's z-test table, the performance targets) equal what
    # `python -m validation readme` writes from the committed JSON
    from validation.readme import README, render
    with open(README) as f:
        text = f.read()
    assert "<!-- generated: validation-table -->" in text and "<!-- generated: performance-targets -->" in text
    assert render(text) == text, "README.md's generated figures are stale: run python -m validation readme"


def test_the_validation_report_is_its_json():
    from validation.run import report_markdown
    with open(os.path.join(ROOT, "docs", "validation", "summary.json")) as f:
        rows = json.load(f)
    with open(os.path.join(ROOT, "docs", "validation", "report.md")) as f:
        md = f.read()
    assert report_markdown(rows) == md, "docs/validation/report.md is not what its summary.json generates"


def test_the_mitsuba_suite_page_is_its_json():
    from validation.mitsuba_suite import markdown
    with open(os.path.join(ROOT, "docs", "validation", "mitsuba-suite.json")) as f:
        rows = json.load(f)
    with open(os.path.join(ROOT, "docs", "validation", "mitsuba-suite.md")) as f:
        md = f.read()
    assert markdown(rows) == md, "docs/validation/mitsuba-suite.md is not what its JSON generates"
