"""Property tests (hypothesis) of the frequency solver over any valid rig and effect values."""
from __future__ import annotations

import math
import signal
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, reject, settings, strategies as st

from cablelink.solver.buckling import buckling_pretension
from cablelink.solver.frequencies import natural_frequencies, sweep
from cablelink.solver.frequency_equation import BucklingError
from cablelink.solver.parameters import PAPER_RIG, Rig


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


def _continuity_case(rig, fraction, name, direction, tally):
    rig = with_pretension(rig, fraction)
    value = getattr(rig, name)
    tally["drawn"] += 1
    # a relative step needs a finite, nonzero value (and T0 means nothing without cables)
    assume(math.isfinite(value) and value != 0.0 and not (name == "T0" and not rig.cables))
    delta = 1e-7
    with watchdog():
        f0 = natural_frequencies(rig, 5)
        try:
            f1 = natural_frequencies(rig.replace(**{name: value * (1 + direction * delta)}), 5)
        except BucklingError:
            reject()
    tally["kept"] += 1
    # a bounded logarithmic sensitivity: no jump, no mode swap
    assert np.all(np.abs(f1 - f0) / f0 <= 200 * delta)


def test_continuous_in_every_parameter():
    """The filtered examples are counted (``assume``): at least 40 % of the drawn ones must be kept."""
    tally = {"drawn": 0, "kept": 0}

    @settings(**SETTINGS)
    @given(rigs, fractions_of_buckling,
           st.sampled_from(["EI", "rho", "L", "mp", "Jp", "D", "k", "k_hub", "e", "T0"]),
           st.sampled_from([-1.0, 1.0]))
    def check(rig, fraction, name, direction):
        _continuity_case(rig, fraction, name, direction, tally)

    check()
    assert tally["kept"] >= 0.4 * tally["drawn"] and tally["kept"] >= 50, tally


def _first_order_regime(rig, name, start, step, limit):
    """A value of ``name``, from ``start`` by factors ``step`` towards the effect's zero, where the
    frequencies differ from ``limit``'s by at most 1e-5 (relative): the first-order regime. None when
    even ``start`` changes them by less than 1e-8 (an effect too weak on this rig to measure a rate)."""
    f_limit = natural_frequencies(limit, 5)
    value = start
    for _ in range(40):
        change = np.max(np.abs(natural_frequencies(rig.replace(**{name: value}), 5) / f_limit - 1))
        if change <= 1e-5:
            break
        value *= step
    return value if change > 1e-8 or value != start else None


def _rate_towards(rig, name, value, step, limit):
    """The differences from ``limit`` at ``value`` and at ``value * step`` (10x nearer the zero): a
    first-order effect makes the second 10x smaller, mode by mode."""
    f_limit = natural_frequencies(limit, 5)
    d_far = natural_frequencies(rig.replace(**{name: value}), 5) - f_limit
    d_near = natural_frequencies(rig.replace(**{name: value * step}), 5) - f_limit
    resolved = np.abs(d_near) > 1e-10 * f_limit            # well above the solver's own precision
    assert np.count_nonzero(resolved) >= 1, (name, value, d_far, d_near)
    ratio = d_far[resolved] / d_near[resolved]
    assert np.all((ratio > 9.0) & (ratio < 11.0)), (name, value, ratio)
    return d_far[resolved]


def _extrapolated_limit(rig, name, value, limit):
    """The frequencies at ``value``, ``value/10`` and ``value/100`` fitted as c + a x + b x^2 (x the
    effect's size) and extrapolated to x = 0: the effect's own limit, returned as c relative to
    ``limit``'s frequencies; and the differences must shrink towards the zero."""
    f_limit = natural_frequencies(limit, 5)
    xs = value * np.array([1.0, 0.1, 0.01])
    d = np.array([natural_frequencies(rig.replace(**{name: x}), 5) - f_limit for x in xs])
    assert np.all(np.abs(d[2]) <= np.abs(d[0]) + 1e-12 * f_limit), (name, d)
    c = np.linalg.solve(np.vander(xs / value, 3, increasing=True), d)[0]
    return c / f_limit


@settings(**SETTINGS)
@given(rigs)
def test_each_effect_approaches_the_papers_model(rig):
    """Each effect, approached from nonzero values, converges to the model without it:

    * a hub spring k_hub -> inf: the clamped root at the first-order rate, O(1/k_hub) (a value 10x
      stiffer, a 10x smaller change), and always a lowering;
    * a payload offset e -> 0: the centred payload (the terms 2 mp e v v' and mp e^2 v'^2 extrapolated
      away); nothing at all without a payload mass;
    * a pretension T0 -> 0+: both cables stay taut, so the limit is the paper's model with *twice* the
      one-cable spring (Eq. 6 for each cable; CONVENTIONS.md ``cable_pretension``), not T0 = 0's.
    """
    paper = rig.replace(k_hub=math.inf, T0=0.0, e=0.0)
    with watchdog():
        K = _first_order_regime(paper, "k_hub", paper.EI / paper.L, 10.0, paper)
        assert K is not None
        assert np.all(_rate_towards(paper, "k_hub", K, 10.0, paper) < 0)
        if paper.mp > 0:
            e = _first_order_regime(paper, "e", 1e-3 * paper.L, 0.1, paper)
            if e is not None:
                assert np.all(np.abs(_extrapolated_limit(paper, "e", e, paper)) < 1e-10)
        else:
            np.testing.assert_allclose(natural_frequencies(paper.replace(e=0.1 * paper.L), 5),
                                       natural_frequencies(paper, 5), rtol=1e-12)
        if paper.cables and paper.k * paper.D > 0:
            both_taut = paper.replace(k=2 * paper.k)
            T0 = _first_order_regime(paper, "T0", 1e-3 * buckling_pretension(paper)[0], 0.1, both_taut)
            if T0 is not None:
                assert np.all(np.abs(_extrapolated_limit(paper, "T0", T0, both_taut)) < 1e-10)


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
