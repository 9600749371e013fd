"""Property tests (hypothesis) of the frequency solver over any valid rig and effect values."""
from __future__ import annotations

import math
import signal
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from solver.buckling import buckling_pretension
from solver.frequencies import natural_frequencies, sweep
from solver.frequency_equation import BucklingError
from solver.parameters import PAPER_RIG, Rig


def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0**x)


rigs = st.builds(
    Rig,
    EI=log_uniform(1e-6, 1e3), rho=log_uniform(1e-3, 1e2), L=log_uniform(0.05, 5.0),
    mp=st.one_of(st.just(0.0), log_uniform(1e-6, 10.0)), Jp=st.one_of(st.just(0.0), log_uniform(1e-9, 1.0)),
    D=st.one_of(st.just(0.0), log_uniform(1e-3, 1.0)), k=st.one_of(st.just(0.0), log_uniform(1e-2, 1e9)),
    cables=st.booleans(), k_hub=st.one_of(st.just(math.inf), log_uniform(1e-3, 1e9)),
    e=st.one_of(st.just(0.0), st.floats(-0.2, 0.5)),
)
fractions_of_buckling = st.one_of(st.just(0.0), st.floats(0.01, 0.9))

SETTINGS = dict(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@contextmanager
def watchdog(seconds=30):
    """A hang guard (not a speed test): root finding must terminate."""
    def fail(*_):
        raise TimeoutError("frequency query did not terminate")
    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def with_pretension(rig, fraction):
    if fraction == 0.0 or not rig.cables:
        return rig
    return rig.replace(T0=fraction * buckling_pretension(rig)[0])


@settings(**SETTINGS)
@given(rigs, fractions_of_buckling)
def test_frequencies_finite_positive_strictly_increasing(rig, fraction):
    rig = with_pretension(rig, fraction)
    with watchdog():
        f = natural_frequencies(rig, 6)
    assert np.all(np.isfinite(f)) and np.all(f > 0)
    assert np.all(np.diff(f) > 0)


@settings(**SETTINGS)
@given(rigs)
def test_cables_never_lower_a_frequency_without_pretension(rig):
    with watchdog():
        without = natural_frequencies(rig, 5, cables=False)
        with_ = natural_frequencies(rig, 5, cables=True)
    assert np.all(with_ >= without * (1 - 1e-12))


@settings(**SETTINGS)
@given(rigs, fractions_of_buckling,
       st.sampled_from(["EI", "rho", "L", "mp", "Jp", "D", "k", "k_hub", "e", "T0"]),
       st.sampled_from([-1.0, 1.0]))
def test_continuous_in_every_parameter(rig, fraction, name, direction):
    rig = with_pretension(rig, fraction)
    value = getattr(rig, name)
    if not math.isfinite(value) or value == 0.0 or (name == "T0" and not rig.cables):
        return
    delta = 1e-7
    with watchdog():
        f0 = natural_frequencies(rig, 5)
        try:
            f1 = natural_frequencies(rig.replace(**{name: value * (1 + direction * delta)}), 5)
        except BucklingError:
            return
    # a bounded logarithmic sensitivity: no jump, no mode swap
    assert np.all(np.abs(f1 - f0) / f0 <= 200 * delta)


@settings(**SETTINGS)
@given(rigs)
def test_each_effect_at_zero_is_the_papers_model(rig):
    paper = rig.replace(k_hub=math.inf, T0=0.0, e=0.0)
    base = natural_frequencies(paper, 5)
    assert np.array_equal(natural_frequencies(paper.replace(T0=0.0, e=0.0), 5), base)
    np.testing.assert_allclose(natural_frequencies(paper.replace(k_hub=1e15 * paper.EI / paper.L), 5), base,
                               rtol=1e-9)


@pytest.mark.parametrize("changes", [
    dict(EI=1e-6), dict(k=1e9), dict(k=1e9, EI=1e-6), dict(mp=1e3, Jp=1e-9), dict(Jp=10.0), dict(k_hub=1e-6),
    dict(L=1e-2, k=1e9), dict(rho=1e-6), dict(e=10.0),
])
def test_extreme_ratios_terminate_with_sound_values(changes):
    rig = PAPER_RIG.replace(**changes)
    with watchdog():
        f = natural_frequencies(rig, 10)
    assert np.all(np.isfinite(f)) and np.all(np.diff(f) > 0)


def test_near_buckling_terminates_and_past_buckling_errors():
    T0_cr = buckling_pretension(PAPER_RIG)[0]
    with watchdog():
        for frac in (0.999, 0.999999, 1 - 1e-12):
            f = natural_frequencies(PAPER_RIG.replace(T0=frac * T0_cr), 5)
            assert np.all(f > 0) and np.all(np.diff(f) > 0)
        with pytest.raises(BucklingError):
            sweep(PAPER_RIG.replace(T0=1.0), "T0", np.linspace(0.1, 2 * T0_cr, 50))
