"""The noise bench's error estimate and its interval (validation/bench_estimator_mitsuba.py): the
bootstrap over seeds agrees with the plain estimate, and its 90 % interval of a ratio between two
renderers of equal noise holds 1 about 90 % of the time."""
import numpy as np

from validation import bench_estimator_mitsuba as B


def renders(rng, n, sigma, shape=(12, 10, 4)):
    """n 'renders' of a made-up image: mean 0.5, Gaussian noise of standard deviation sigma."""
    return [0.5 + sigma * rng.standard_normal(shape) for _ in range(n)]


def test_bootstrap_centres_on_the_estimate():
    rng = np.random.default_rng(3)
    imgs = renders(rng, 32, 0.1)
    b = B.relvar_bootstrap(imgs, rng, boot=300)
    plain = B.relvar(imgs)
    assert abs(plain - 0.01 / 0.51 ** 2) < 0.15 * plain          # the estimate itself: sigma^2 / (mean + eps)^2
    # the resamplings centre on it, low by the bootstrap's (n - 1) / n for a variance (the same factor on
    # both sides of a ratio)
    assert abs(np.mean(b) - plain * 31 / 32) < 0.01 * plain
    assert 0.005 * plain < np.std(b) < 0.2 * plain                # and spread (one image: relative sd ~ 1/sqrt(16 n))


def test_ratio_interval_is_calibrated():
    rng = np.random.default_rng(4)
    holds = 0
    for _ in range(60):
        # few pixels, so that the ratio's spread over seeds is wide enough to test the interval
        a, b = renders(rng, 32, 0.1, (2, 2, 3)), renders(rng, 32, 0.1, (2, 2, 3))
        lo, hi = B.ratio_interval(B.relvar_bootstrap(a, rng, 300), B.relvar_bootstrap(b, rng, 300))
        assert lo < hi
        holds += lo <= 1.0 <= hi
    assert 45 <= holds <= 60                                       # 90 % nominal: 54 expected of 60


def test_interval_excludes_one_when_the_noise_differs():
    rng = np.random.default_rng(5)
    lo, hi = B.ratio_interval(B.relvar_bootstrap(renders(rng, 32, 0.15), rng),
                              B.relvar_bootstrap(renders(rng, 32, 0.1), rng))
    assert 1.8 < lo < 2.25 < hi < 2.8                               # true ratio 2.25
