"""The benchmark documents are what their JSON says: each generated Markdown table equals its
generator's output for the JSON the same run wrote, so a figure typed or edited by hand in a
docs/benchmarks/*.md, docs/benchmarks.md, docs/addon.md or docs/robustness.md (or a JSON changed without its table) fails here."""
from __future__ import annotations

import json
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(ROOT, "docs", "benchmarks")


def _cluster(doc):
    from validation.bench_cluster import markdown
    return markdown(doc["measured"], doc["model"], doc["measured"].get("quick", False))


def _marching(doc):
    from validation.bench_marching import markdown
    return markdown(doc, False)


# each page (under docs/), written beside the JSON of the same name by this generator in validation/:
# (module, function of the JSON), or a function of the JSON where the generator takes more
PAGES = {f"benchmarks/{name}.md": ("bench_" + name.replace("-", "_"), fn) for name, fn in (
    ("render", "markdown"), ("rays", "markdown"), ("threads", "markdown"), ("skips", "markdown"),
    ("blender_export", "markdown"), ("estimator", "_markdown"), ("estimator-mitsuba", "_markdown"),
    ("denoise", "_markdown"), ("adaptive", "markdown"), ("viewport", "markdown"))}
PAGES |= {"benchmarks/cluster.md": _cluster, "benchmarks/marching.md": _marching,
          "addon.md": ("addon_gallery", "markdown"), "validation/mitsuba-suite.md": ("mitsuba_suite", "markdown"),
          "validation/mitsuba-wild.md": ("mitsuba_wild", "markdown"), "validation/albedo.md": ("albedo", "markdown")}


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


@pytest.mark.parametrize("page", sorted(PAGES))
def test_a_page_is_its_json(page):
    path = os.path.join(ROOT, "docs", page)
    with open(os.path.splitext(path)[0] + ".json") as f:
        doc = json.load(f)
    with open(path) as f:
        md = f.read()
    gen = PAGES[page]
    if isinstance(gen, tuple):
        import importlib
        gen = getattr(importlib.import_module(f"validation.{gen[0]}"), gen[1])
    assert gen(doc) == md, f"docs/{page} is not what its JSON generates"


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
