"""The performance summary (validation/bench_perf.py) reads the benchmarks' JSON and judges each
target from the figures there: checked on small made-up JSON files, both sides of each goal."""
import json

from validation import bench_perf


def write(tmp_path, name, data):
    (tmp_path / f"{name}.json").write_text(json.dumps(data))


def test_targets_are_judged_from_the_figures(tmp_path):
    write(tmp_path, "rays", {"triangles": 1000, "ours_build_s": 1.4, "embree_build_s": 1.0,
                             "ours_bytes_per_triangle": 120.0, "ply_load_s": 0.2, "card_speedup": 11.0,
                             "queries": [{"rays": "primary", "query": "closest", "ratio_ours_over_embree": 0.99,
                                          "hit_agreement": 1.0},
                                         {"rays": "random", "query": "closest", "ratio_ours_over_embree": 0.81,
                                          "hit_agreement": 1.0},
                                         {"rays": "diffuse", "query": "closest", "ratio_ours_over_embree": 0.9,
                                          "hit_agreement": 0.5}]})
    write(tmp_path, "render", {"cornell": {"integrator": "path", "rows": [
        {"renderer": "ours (stratified)", "efficiency_vs_mitsuba": 1.1, "efficiency": 30.0},
        {"renderer": "ours (independent)", "efficiency_vs_mitsuba": 0.9, "efficiency": 24.5},
        {"renderer": "Cycles (CPU)", "efficiency_vs_mitsuba": 0.5, "efficiency": 10.5}]}})
    write(tmp_path, "threads", [{"scene": "a", "speedup": 1.95}, {"scene": "b", "speedup": 1.85}])
    rows = {r["what"].split(" (")[0] if r["group"] == "1 rays" else r["what"]: r for r in bench_perf.targets(str(tmp_path))}
    assert rows["primary closest rays/s vs Embree"]["met"] is False          # 0.99 < 1.0
    assert rows["random closest rays/s vs Embree"]["met"] is True            # 0.81 >= 0.8
    assert rows["diffuse closest rays/s vs Embree"]["met"] is False          # fast, but the hits disagree
    assert rows["BVH build of 1000 triangles vs Embree's commit"]["met"] is True
    assert rows["mesh + BVH bytes per triangle"]["met"] is False
    assert rows["binary PLY load"]["met"] is True
    assert rows["card 512x512 64 spp vs the seed program (g++ -O2)"]["met"] is True
    assert rows["cornell (path): efficiency vs Mitsuba llvm, both independent"]["met"] is False   # 0.9: same sampler
    cyc = rows["cornell: efficiency vs Cycles, each its default sampler (Mitsuba reference)"]
    assert cyc["measured"] == "2.86x" and cyc["met"] is False                 # 30 / 10.5 < 3
    assert rows["a 2 threads vs 1"]["met"] is True and rows["b 2 threads vs 1"]["met"] is False


def test_summary_names_what_is_missed(tmp_path):
    write(tmp_path, "threads", [{"scene": "a", "speedup": 1.5}])
    out = tmp_path / "benchmarks"
    out.mkdir()
    (out / "threads.json").write_text((tmp_path / "threads.json").read_text())
    text = bench_perf.summary(str(out), str(tmp_path / "benchmarks.md"), quick=True)
    assert "| 4 threads: a 2 threads vs 1 | 1.50x | >= 1.9x | **no** |" in text
    assert "**threads**" in text and (tmp_path / "benchmarks.md").read_text() == text
    assert json.loads((out / "perf.json").read_text())["targets"][0]["met"] is False
