"""solver/roots.py: Brent's method without scipy, against scipy.optimize.brentq itself (bit for bit)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from cablelink.solver import buckling
from cablelink.solver.parameters import Rig
from cablelink.solver.roots import brent_root

FUNCTIONS = {
    "cubic": (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),
    "cos - x": (lambda x: math.cos(x) - x, 0.0, 1.0),
    "steep exp": (lambda x: math.expm1(40 * x) - 1e3, -1.0, 1.0),
    "three roots": (lambda x: (x - 0.3) * (x + 2) * (x - 5), -1.0, 2.0),
    "tan": (lambda x: math.tan(x) - 4 * x, 0.5, 1.5),
    "root at the end": (lambda x: x - 1.0, 1.0, 3.0),
    "huge scale": (lambda x: 1e200 * (x - 7.25e-3), 0.0, 1.0),
}


@pytest.mark.parametrize("name", FUNCTIONS)
@pytest.mark.parametrize("tols", [dict(), dict(xtol=1e-300, rtol=8.9e-16), dict(xtol=1e-3, rtol=1e-6)])
def test_same_root_to_the_last_bit_as_scipy(name, tols):
    f, a, b = FUNCTIONS[name]
    for lo, hi in ((a, b), (b, a)):
        assert brent_root(f, lo, hi, **tols) == brentq(f, lo, hi, **tols)


def test_random_brackets_of_a_sine_agree_bit_for_bit():
    rng = np.random.default_rng(13)
    for _ in range(200):
        w, phase = rng.uniform(0.5, 30.0), rng.uniform(0.0, 2 * math.pi)

        def f(x):
            return math.sin(w * x + phase) + 0.3 * x

        a, b = sorted(rng.uniform(-3.0, 3.0, 2))
        if f(a) * f(b) > 0:
            continue
        assert brent_root(f, a, b, xtol=1e-300, rtol=8.9e-16) == brentq(f, a, b, xtol=1e-300, rtol=8.9e-16)


def test_errors_as_scipy_raises_them():
    with pytest.raises(ValueError, match="different signs"):
        brent_root(lambda x: x * x + 1, -1.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brent_root(lambda x: math.nan if x > 0.25 else x - 0.5, 0.0, 1.0)
    with pytest.raises(RuntimeError):
        brent_root(lambda x: x**3 - 2 * x - 5, 2.0, 3.0, maxiter=2)
    with pytest.raises(RuntimeError):
        brentq(lambda x: x**3 - 2 * x - 5, 2.0, 3.0, maxiter=2)
    for solver in (brent_root, brentq):         # a ninth-order root: neither converges in 100 steps
        with pytest.raises(RuntimeError):
            solver(lambda x: (x - 0.3) ** 9, -1.0, 2.0)
    with pytest.raises(ValueError, match="rtol"):
        brent_root(lambda x: x, -1.0, 1.0, rtol=1e-16)


@pytest.mark.parametrize("rig", [Rig(), Rig(EI=0.1775, k=3700.0, k_hub=2e3), Rig(L=0.9, D=0.05, k=12e3),
                                 Rig(k_s=40.0, s_k=0.2), Rig(k_s=5.0, s_k=0.45, EI=0.3)])
def test_the_buckling_pretension_is_what_scipy_brentq_gave(rig, monkeypatch):
    """The answer `cablelink freq` prints is the one of the scipy root finder it replaced."""
    def ours():
        buckling._critical_pretension.cache_clear()
        buckling._critical_pretension_layout.cache_clear()
        return buckling.buckling_pretension(rig), buckling.buckling_pretension_layout(rig)

    mine = ours()
    monkeypatch.setattr(buckling, "brent_root", lambda f, a, b, **kw: brentq(f, a, b, **kw))
    theirs = ours()
    buckling._critical_pretension.cache_clear()
    buckling._critical_pretension_layout.cache_clear()
    assert mine == theirs
    assert all(math.isfinite(v) and v > 0 for pair in mine for v in pair)
