"""The noise bench's error estimate and its interval (validation/bench_estimator_mitsuba.py): the
leave-one-out estimates agree with the plain estimate, and the 90 % interval of a ratio between two
renderers of equal noise holds 1 about 90 % of the time, and excludes it when one is noisier."""
import numpy as np

from validation import bench_estimator_mitsuba as B


def renders(rng, n, sigma, shape=(12, 10, 4)):
    """n 'renders' of a made-up image: mean 0.5, Gaussian noise of standard deviation sigma."""
    return [0.5 + sigma * rng.standard_normal(shape) for _ in range(n)]


def test_leave_one_out_estimates_are_the_estimate_without_that_render():
    rng = np.random.default_rng(3)
    imgs = renders(rng, 32, 0.1)
    jk = B.relvar_jackknife(imgs)
    plain = B.relvar(imgs)
    assert abs(plain - 0.01 / 0.51 ** 2) < 0.15 * plain           # the estimate: sigma^2 / (mean + eps)^2
    for i in (0, 17, 31):                                          # each is relvar without render i
        assert abs(jk[i] - B.relvar(imgs[:i] + imgs[i + 1:])) < 1e-12 * plain
    assert abs(np.mean(jk) - plain) < 0.01 * plain


def interval(rng, sigma_a, sigma_b, shape):
    a, b = renders(rng, 32, sigma_a, shape), renders(rng, 32, sigma_b, shape)
    r = B.relvar(a) / B.relvar(b)
    return r, B.ratio_interval(r, B.relvar_jackknife(a), B.relvar_jackknife(b))


def test_ratio_interval_is_calibrated():
    rng = np.random.default_rng(4)
    holds = 0
    for _ in range(80):
        # few pixels, so that the ratio's spread over seeds is wide enough to test the interval
        r, (lo, hi) = interval(rng, 0.1, 0.1, (2, 2, 3))
        assert lo < r < hi
        holds += lo <= 1.0 <= hi
    assert 62 <= holds <= 80                                       # 90 % nominal: 72 expected of 80


def test_interval_excludes_one_when_the_noise_differs():
    r, (lo, hi) = interval(np.random.default_rng(5), 0.15, 0.1, (12, 10, 4))
    assert 1.8 < lo < 2.25 < hi < 2.8                               # true ratio 2.25
