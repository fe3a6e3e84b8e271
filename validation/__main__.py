"""python -m validation COMMAND

    bench perf [--quick] [--out DIR] [--summary-only] [--skip STEPS]   every performance benchmark and the targets' table
    bench marching [--quick] [--out DIR]   run time against error for ray marching
    bench rays [--triangles N] [--out DIR] ray queries and rendering against Embree (baseline)
    bench render [--quick] [--out DIR] [--cluster ADDRESS]   run time against error, ours against Mitsuba 3
    bench cluster [--quick] [--out DIR]    Dask overhead on this machine and a model for N machines
    bench adaptive [--quick] [--out DIR]   adaptive against uniform sampling, error at equal time
    bench threads [--quick] [--out DIR]    1 against 2 threads on every validation scene
    bench skips [--quick] [--out DIR]      the acceleration skips (world mesh, direct objects), on against off
    bench estimator [--quick] [--out DIR] [--scenes NAMES]   noise per sample against Cycles on Blender's scenes
    bench denoise [--quick] [--out DIR] [--scenes NAMES] [--spp N]   denoised renders against Cycles' denoised ones
    bench blender-export [--counts N,M] [--out DIR]   many instances: export and build against Cycles' sync
    bench viewport [--scenes A,B] [--size WxH]  the Rendered viewport's latencies, F12 beside Cycles
    bench blender [--scenes A,B] [--size WxH]   the same (its table also in docs/addon.md)
    stress [--quick] [--out DIR] [--only NAME]   the numerical stability stress suite
    run [--quick] [--out DIR] [--cluster ADDRESS]   every validation scene against Mitsuba 3
    mitsuba-suite [SCENE.xml ...]          Mitsuba's own render tests (shared/mitsuba-tests)
    mitsuba-wild [--extra DIR] [--only NAME]   Mitsuba scenes from others, unmodified, ours against Mitsuba
    albedo [--samples N]                   every BSDF's directional albedo against Mitsuba's (docs/validation/albedo.md)
    compare SCENE [--spp N] [--size WxH]   our path tracer against Mitsuba 3 (z-test)
    card [--out DIR]                       the business card against the seed's program
    addon-gallery [--spp N] [--out DIR]    Blender set-ups exported and rendered by us and by Cycles (docs/addon.md)
    readme [--check]                       README.md's generated figures, from the committed JSON
"""
import importlib
import sys


# command words -> the module whose main() takes the remaining arguments (imported on use)
COMMANDS = {("bench", "render"): "bench_render", ("bench", "rays"): "bench_rays", ("bench", "cluster"): "bench_cluster",
            ("bench", "adaptive"): "bench_adaptive", ("bench", "threads"): "bench_threads",
            ("bench", "skips"): "bench_skips", ("bench", "estimator"): "bench_estimator",
            ("bench", "denoise"): "bench_denoise", ("bench", "blender-export"): "bench_blender_export",
            ("bench", "viewport"): "bench_viewport",
            ("bench", "blender"): "bench_viewport",
            ("bench", "perf"): "bench_perf", ("bench", "marching"): "bench_marching", ("stress",): "stress",
            ("mitsuba-suite",): "mitsuba_suite", ("mitsuba-wild",): "mitsuba_wild", ("albedo",): "albedo", ("run",): "run", ("compare",): "compare", ("card",): "card",
            ("addon-gallery",): "addon_gallery", ("readme",): "readme"}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    for words, module in COMMANDS.items():
        if tuple(argv[:len(words)]) == words:
            return importlib.import_module(f".{module}", __package__).main(argv[len(words):])
    print(__doc__.strip())
    return 0 if argv in ([], ["-h"], ["--help"]) else 2


if __name__ == "__main__":
    sys.exit(main())
