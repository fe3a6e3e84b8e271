"""python -m validation COMMAND

    bench marching [--quick] [--out DIR]   run time against error for ray marching
    bench rays [--triangles N] [--out DIR] ray queries and rendering against Embree (baseline)
    bench render [--quick] [--out DIR] [--cluster ADDRESS]   run time against error, ours against Mitsuba 3
    bench cluster [--quick] [--out DIR]    Dask overhead on this machine and a model for N machines
    bench adaptive [--quick] [--out DIR]   adaptive against uniform sampling, error at equal time
    bench threads [--quick] [--out DIR]    1 against 2 threads on every validation scene
    bench skips [--quick] [--out DIR]      the acceleration skips (world mesh, direct objects), on against off
    stress [--quick] [--out DIR] [--only NAME]   the numerical stability stress suite
    run [--quick] [--out DIR] [--cluster ADDRESS]   every validation scene against Mitsuba 3
    mitsuba-suite [SCENE.xml ...]          Mitsuba's own render tests (shared/mitsuba-tests)
    compare SCENE [--spp N] [--size WxH]   our path tracer against Mitsuba 3 (z-test)
    card [--out DIR]                       the business card against the seed's program
"""
import sys


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:2] == ["bench", "render"]:
        from .bench_render import main as run
        return run(argv[2:])
    if argv[:2] == ["bench", "rays"]:
        from .bench_rays import main as run
        return run(argv[2:])
    if argv[:2] == ["bench", "cluster"]:
        from .bench_cluster import main as run
        return run(argv[2:])
    if argv[:2] == ["bench", "adaptive"]:
        from .bench_adaptive import main as run
        return run(argv[2:])
    if argv[:2] == ["bench", "threads"]:
        from .bench_threads import main as run
        return run(argv[2:])
    if argv[:2] == ["bench", "skips"]:
        from .bench_skips import main as run
        return run(argv[2:])
    if argv[:2] == ["bench", "marching"]:
        from .bench_marching import main as run
        return run(argv[2:])
    if argv[:1] == ["stress"]:
        from .stress import main as run
        return run(argv[1:])
    if argv[:1] == ["mitsuba-suite"]:
        from .mitsuba_suite import main as run
        return run(argv[1:])
    if argv[:1] == ["run"]:
        from .run import main as run
        return run(argv[1:])
    if argv[:1] == ["compare"]:
        from .compare import main as run
        return run(argv[1:])
    if argv[:1] == ["card"]:
        from .card import main as run
        return run(argv[1:])
    print(__doc__.strip())
    return 0 if argv in ([], ["-h"], ["--help"]) else 2


if __name__ == "__main__":
    sys.exit(main())
