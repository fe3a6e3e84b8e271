"""Reflection, Snell refraction, total internal reflection and Fresnel (scalar probes)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tracer import _core


def unit(*v):
    a = np.array(v, float)
    return tuple(a / np.linalg.norm(a))


def test_mirror_reflection():
    d = unit(1, 0, -1)
    assert np.allclose(_core.reflect(d, (0, 0, 1)), unit(1, 0, 1))


@pytest.mark.parametrize("theta_deg,eta", [(0, 1 / 1.5), (30, 1 / 1.5), (60, 1 / 1.33), (20, 1.5)])
def test_snell_law(theta_deg, eta):
    th = math.radians(theta_deg)
    d = (math.sin(th), 0.0, -math.cos(th))
    t = _core.refract(d, (0, 0, 1), eta)
    assert t is not None
    assert np.linalg.norm(t) == pytest.approx(1.0)
    sin_t = math.hypot(t[0], t[1])
    assert sin_t == pytest.approx(eta * math.sin(th), abs=1e-12)   # n1 sin i = n2 sin t
    assert t[2] < 0 and t[0] >= 0                                   # continues through, same side of the normal plane


def test_total_internal_reflection():
    crit = math.asin(1 / 1.5)
    below = math.radians(math.degrees(crit) - 0.5)
    above = math.radians(math.degrees(crit) + 0.5)
    assert _core.refract((math.sin(below), 0, -math.cos(below)), (0, 0, 1), 1.5) is not None
    assert _core.refract((math.sin(above), 0, -math.cos(above)), (0, 0, 1), 1.5) is None
    assert _core.fresnel(math.cos(above), 1.5, 1.0, True) == 1.0
    assert _core.fresnel(math.cos(above), 1.5, 1.0, False) == 1.0


def test_fresnel_values():
    r0 = ((1.5 - 1) / 2.5) ** 2
    assert _core.fresnel(1.0, 1.0, 1.5, True) == pytest.approx(r0)
    assert _core.fresnel(1.0, 1.0, 1.5, False) == pytest.approx(r0)
    assert _core.fresnel(0.0, 1.0, 1.5, True) == pytest.approx(1.0)
    # Brewster's angle: p-polarised reflectance vanishes, R = Rs / 2
    tb = math.atan(1.5)
    ct = math.cos(math.asin(math.sin(tb) / 1.5))
    rs = ((math.cos(tb) - 1.5 * ct) / (math.cos(tb) + 1.5 * ct)) ** 2
    assert _core.fresnel(math.cos(tb), 1.0, 1.5, True) == pytest.approx(rs / 2, rel=1e-12)
    # index matching: no reflection at any angle
    for c in (1.0, 0.5, 0.1):
        assert _core.fresnel(c, 1.3, 1.3, True) == pytest.approx(0.0, abs=1e-15)
