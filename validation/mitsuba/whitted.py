"""A Whitted-style reference integrator written with Mitsuba's Python API, so that our
`whitted` integrator on physically based materials has an independent reference.

What it computes, as ours does (tracer/csrc/integrators/whitted.c): at every hit, the
emission seen there plus next-event estimation of the lights on the material's smooth lobes
(light sampling only, shadow rays tested); then, if the material is purely specular (its
lobes all delta: mirrors, glass), one more bounce through it, up to `max_depth` bounces after
the eye ray; a ray leaving the scene sees the environment.  Ours follows both branches of
glass deterministically and takes every light once, this one samples a branch (weight F or
1 - F folded into Mitsuba's sample weight) and a light: the same expectation, which is what
the z-test compares.  Vectorised with masks, so it runs in the LLVM variants as in scalar.

    import mitsuba as mi; from validation.mitsuba.whitted import register; register()
    mi.load_dict({... "integrator": {"type": "tracer_whitted", "max_depth": 8}})
"""
from __future__ import annotations

_REGISTERED: set[str] = set()


def register() -> None:
    """Register `tracer_whitted` for the current Mitsuba variant (once per variant)."""
    import drjit as dr
    import mitsuba as mi
    variant = mi.variant()
    if variant in _REGISTERED:
        return

    class TracerWhitted(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.max_depth = props.get("max_depth", 8)

        def sample(self, scene, sampler, ray, medium=None, active=True):
            ray = mi.Ray3f(ray)
            active = mi.Bool(active)
            L = mi.Spectrum(0.0)
            beta = mi.Spectrum(1.0)
            ctx = mi.BSDFContext()
            env = scene.environment()
            for depth in range(self.max_depth + 1):
                si = scene.ray_intersect(ray, active)
                miss = active & ~si.is_valid()
                if env is not None:
                    L += dr.select(miss, beta * env.eval(si, miss), 0.0)
                active &= si.is_valid()
                emitter = si.emitter(scene, active)
                L += dr.select(active, beta * emitter.eval(si, active), 0.0)
                bsdf = si.bsdf(ray)
                smooth = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
                ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(smooth), True, smooth)
                f = bsdf.eval(ctx, si, si.to_local(ds.d), smooth)
                L += dr.select(smooth & (ds.pdf != 0.0), beta * f * em_weight, 0.0)
                if depth == self.max_depth:
                    break
                specular = active & ~mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
                bs, weight = bsdf.sample(ctx, si, sampler.next_1d(specular), sampler.next_2d(specular), specular)
                beta *= dr.select(specular, weight, 0.0)
                active = specular & (dr.max(beta) > 0.0)
                ray = si.spawn_ray(si.to_world(bs.wo))
            return L, mi.Bool(True), []

        def aov_names(self):
            return []

        def to_string(self):
            return f"TracerWhitted[max_depth={self.max_depth}]"

    mi.register_integrator("tracer_whitted", lambda props: TracerWhitted(props))
    _REGISTERED.add(variant)
