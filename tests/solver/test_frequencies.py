"""The exact frequency solver against what it did not compute.

References: the paper's printed Tables 2 and 4 (tests/data), classical beam
roots and buckling loads, the closed-form tip-mass cantilever equation and the
paper's own 4x4 determinant (Eqs. 31-34) solved in 30-digit arithmetic
(mpmath), and the independent finite-element model of solver/fem.py.
"""
from __future__ import annotations

import csv
import math
import zlib
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

import mpmath as mp

import numpy as np
import pytest

from cablelink.solver.buckling import buckling_pretension, critical_load
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import analyse, empirical_fundamental, natural_frequencies, sweep
from cablelink.solver.frequency_equation import BucklingError, Groups, eigen_count, eigenvalues, groups_of
from cablelink.solver.mode_shapes import mode_shapes
from cablelink.solver.parameters import PAPER_RIG, ParameterError, Rig, nondimensional, paper_cable_spring, with_material
from cablelink.solver.scenario import load_scenario

from random_rigs import random_rigs

DATA = Path(__file__).parent / "data"


def _rows(name):
    with open(DATA / name) as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _unit(**kw):
    """A rig in units where EI = rho = L = 1, so lam^2 = omega."""
    base = dict(EI=1.0, rho=1.0, L=1.0, mp=0.0, Jp=0.0, D=0.0, k=0.0, cables=False)
    base.update(kw)
    return Rig(**base)


def _lam(rig, modes=5):
    return eigenvalues(groups_of(rig), modes)[0]


# ---------------------------------------------------------------- the paper


@pytest.mark.parametrize("material", ["steel", "copper", "aluminium"])
@pytest.mark.parametrize("cables", [False, True])
def test_tables_2_and_4_to_every_printed_digit(material, cables):
    rig = load_scenario(f"tang2021-{material}").rig
    ours = natural_frequencies(rig, 5, cables=cables)
    for row in _rows("tang2021_tables_2_4.csv"):
        if row["material"] != material or (row["cables"] == "true") != cables:
            continue
        printed = row["printed_hz"]
        decimals = len(printed.split(".")[1])
        value = ours[int(row["mode"]) - 1]
        if (material, cables, row["mode"]) == ("copper", True, "1"):
            # The paper's slip: copper with cables, mode 1 is 2.0035 Hz (printed 2.001).
            assert round(value, 4) == 2.0035
            assert abs(value - float(printed)) / float(printed) > 1e-3
            continue
        # Every printed digit: ours rounded to the printed places, either directly or (steel with
        # cables, mode 5: 60.284988 printed 60.29) via the paper's one-more-digit value, half up.
        direct = f"{value:.{decimals}f}"
        double = str(Decimal(f"{value:.{decimals + 1}f}").quantize(Decimal(printed), rounding=ROUND_HALF_UP))
        assert printed in (direct, double), (material, cables, row["mode"], value)


def test_paper_scenarios_scale_only_EI():
    steel = load_scenario("tang2021-steel").rig
    for name, E in (("copper", 110e9), ("aluminium", 69e9)):
        rig = load_scenario(f"tang2021-{name}").rig
        assert rig.rho == steel.rho == 0.164
        assert rig.EI == pytest.approx(steel.EI * E / 207e9, rel=1e-15)
        assert with_material(steel, name).EI == pytest.approx(rig.EI, rel=1e-15)


def _paper_determinant_mp(rig, beta):
    """Eqs. 31-34 exactly as printed (sinh/cosh basis), in mpmath."""
    rho, EI, L, Jp, mp_ = (mp.mpf(x) for x in (rig.rho, rig.EI, rig.L, rig.Jp, rig.mp))
    kc = mp.mpf(rig.k) * mp.mpf(rig.D) ** 2 / (mp.mpf(rig.D) ** 2 + L**2) if rig.cables else 0
    w2 = beta**4 * EI / rho
    bL = beta * L
    s, c, S, C = mp.sin(bL), mp.cos(bL), mp.sinh(bL), mp.cosh(bL)
    b3 = beta**3
    H = mp.matrix([
        [-rho * s - Jp * b3 * c, Jp * b3 * s - rho * c, rho * S - Jp * b3 * C, rho * C - Jp * b3 * S],
        [-mp_ * w2 * s + EI * b3 * c + kc * s, -mp_ * w2 * c - EI * b3 * s + kc * c,
         -mp_ * w2 * S - EI * b3 * C + kc * S, -mp_ * w2 * C - EI * b3 * S + kc * C],
        [0, 1, 0, 1],
        [1, 0, 1, 0],
    ])
    return mp.det(H)


@pytest.mark.parametrize("cables", [False, True])
def test_roots_match_the_papers_determinant_in_30_digits(cables):
    mp.mp.dps = 30
    rig = PAPER_RIG.replace(cables=cables)
    lam = _lam(rig, 8)
    for x in lam:
        lo, hi = (mp.mpf(x) * (1 + d) / mp.mpf(rig.L) for d in (-1e-6, 1e-6))
        beta = mp.findroot(lambda b: _paper_determinant_mp(rig, b), (lo, hi), solver="illinois", verify=False)
        assert abs(float(beta * rig.L) - x) / x < 1e-13


def test_empirical_formula_eq36_and_its_printed_slip():
    # Eq. 36 gives the printed 1.372 Hz; its printed 8.26 rad/s is a slip for 8.618 rad/s.
    f = empirical_fundamental(PAPER_RIG)
    assert f"{f:.3f}" == "1.372"
    assert 2 * math.pi * f == pytest.approx(8.618, abs=5e-4)


def _printed_table(material):
    """{(cables, mode): printed string} of Tables 2 and 4 for one material."""
    return {(row["cables"] == "true", int(row["mode"])): row["printed_hz"]
            for row in _rows("tang2021_tables_2_4.csv") if row["material"] == material}


def _half_unit(printed: str) -> float:
    """Half a unit of the last printed digit: the rounding bound of a printed value."""
    return 0.5 * 10.0 ** -len(printed.split(".")[1])


@pytest.mark.parametrize("material", ["steel", "copper", "aluminium"])
def test_chi_eq37_from_the_printed_tables(material):
    """chi of analyse() against Eq. 37 evaluated on the printed frequencies of Tables 2 and 4, within the
    bound their rounding allows (copper with cables, mode 1 is the paper's slip: compared with 2.0035)."""
    a = analyse(load_scenario(f"tang2021-{material}").rig)
    table = _printed_table(material)
    for mode in range(1, 6):
        w, wo = table[True, mode], table[False, mode]
        dw, dwo = _half_unit(w), _half_unit(wo)
        if (material, mode) == ("copper", 1):
            w, dw = "2.0035", 5e-5
        chi_printed = (float(w) - float(wo)) / float(wo)
        bound = (1 + chi_printed) * (dw / float(w) + dwo / float(wo))
        assert abs(a.chi[mode - 1] - chi_printed) <= bound, (material, mode, a.chi[mode - 1], chi_printed, bound)


def test_chi_as_fig5_describes_it():
    """Fig. 5's reading: chi > 0 in every mode, largest in modes 1 and 2, aluminium's highest throughout."""
    chis = {m: np.array(analyse(load_scenario(f"tang2021-{m}").rig).chi) for m in ("steel", "copper", "aluminium")}
    for c in chis.values():
        assert np.all(c > 0) and min(c[:2]) > max(c[2:])
    assert np.all(chis["aluminium"] > np.maximum(chis["steel"], chis["copper"]))


def test_nondimensional_groups_are_what_the_frequencies_depend_on():
    """Eq. 39's groups (Mp, Gamma_p, K) and the cable spring checked against the solver, not restated: a rig
    with every length s times, rho r times and EI c times, and mp, Jp, k scaled to keep its dynamics similar
    (a mass as rho L, an inertia as rho L^3, a spring as EI/L^3), has the same groups, a cable spring c/s^3
    times, and every frequency sqrt(c/(r s^4)) times the paper rig's, as the frequency equation answers it."""
    s, r, c = 1.7, 0.6, 2.3
    rig = PAPER_RIG
    similar = rig.replace(L=s * rig.L, D=s * rig.D, rho=r * rig.rho, EI=c * rig.EI, mp=r * s * rig.mp,
                          Jp=r * s**3 * rig.Jp, k=c / s**3 * rig.k)
    f, f_similar = natural_frequencies(rig, 5), natural_frequencies(similar, 5)
    assert np.allclose(f_similar, math.sqrt(c / (r * s**4)) * np.asarray(f), rtol=1e-9, atol=0)
    groups, groups_similar = nondimensional(rig), nondimensional(similar)
    assert set(groups) == {"Mp", "Gamma_p", "K"}
    for name, value in groups.items():
        assert groups_similar[name] == pytest.approx(value, rel=1e-12), name
    # and they are not invariant under a change the frequencies do see (each group moves with its own value)
    for name, changed in (("Mp", rig.replace(mp=2 * rig.mp)), ("Gamma_p", rig.replace(Jp=2 * rig.Jp)),
                          ("K", rig.replace(k=2 * rig.k))):
        assert nondimensional(changed)[name] == pytest.approx(2 * groups[name], rel=1e-12), name
    assert paper_cable_spring(similar) == pytest.approx(c / s**3 * paper_cable_spring(rig), rel=1e-12)


# ---------------------------------------------------------------- classical beams


def test_clamped_free_roots_to_1e_9():
    ref = [float(r["value"]) for r in _rows("classical_beams.csv") if r["case"] == "clamped_free"]
    np.testing.assert_allclose(_lam(_unit(), 5), ref, atol=1e-8)
    np.testing.assert_allclose(_lam(_unit(), 5), ref, rtol=1e-9)


def test_clamped_free_twenty_modes_solve_1_plus_cos_cosh():
    mp.mp.dps = 40
    lam = _lam(_unit(), 20)
    for n, x in enumerate(lam, start=1):
        root = mp.findroot(lambda t: (1 + mp.cos(t) * mp.cosh(t)) / mp.cosh(t), (n - 0.5) * mp.pi)
        assert abs(float(root) - x) / x < 1e-14
    n = np.arange(1, 21)
    np.testing.assert_allclose(lam[12:], (n[12:] - 0.5) * np.pi, rtol=1e-14)   # e^-lam asymptote


def test_stiff_tip_spring_gives_clamped_pinned():
    ref = [float(r["value"]) for r in _rows("classical_beams.csv") if r["case"] == "clamped_pinned"]
    errors = []
    for Kt in (1e6, 1e8, 1e12):
        lam = eigenvalues(Groups.from_arrays(EI=1, rho=1, L=1, mp=0, Jp=0, D=1, k=2 * Kt, cables=1,
                                             k_hub=np.inf, T0=0, e=0), 3)[0]
        errors.append(np.max(np.abs(lam - ref)))
    # the spring's correction falls as 1/Kt: the limit is approached at that rate
    assert errors[-1] < 1e-8
    assert errors[0] / errors[1] == pytest.approx(100, rel=0.05)


@pytest.mark.parametrize("Mp, Gamma", [(0.5, 0.0), (1.0, 0.0), (0.3, 0.05), (2.0, 0.5), (0.1016, 0.0998)])
def test_tip_mass_cantilever_closed_form(Mp, Gamma):
    mp.mp.dps = 30
    table = {float(r["Mp"]): float(r["beta1L"]) for r in _rows("laura_tip_mass.csv")}

    def f(x):
        c, s, C, S = mp.cos(x), mp.sin(x), mp.cosh(x), mp.sinh(x)
        return 1 + c * C + x * Mp * (c * S - s * C) - x**3 * Gamma * (s * C + c * S) + x**4 * Mp * Gamma * (1 - c * C)

    lam = _lam(_unit(mp=Mp, Jp=Gamma), 4)
    for x in lam:
        assert abs(float(mp.findroot(f, x)) - x) / x < 1e-13
    if Gamma == 0 and Mp in table:
        assert lam[0] == pytest.approx(table[Mp], abs=6e-6)


def test_cables_along_the_link_add_no_stiffness():
    rig = PAPER_RIG.replace(D=0.0)
    np.testing.assert_allclose(natural_frequencies(rig, 5, cables=True),
                               natural_frequencies(rig, 5, cables=False), rtol=1e-14)


def test_buckling_loads():
    rig = PAPER_RIG
    ref = {r["case"]: float(r["value"]) for r in _rows("classical_beams.csv") if r["case"].startswith("buckling")}
    assert critical_load(rig, 0.0) * rig.L**2 / rig.EI == pytest.approx(ref["buckling_clamped_free"], rel=1e-9)
    assert critical_load(rig, 1e12) * rig.L**2 / rig.EI == pytest.approx(ref["buckling_clamped_pinned"], rel=1e-7)
    T0, P = buckling_pretension(rig)
    assert T0 == pytest.approx(5.005, abs=5e-4) and P == pytest.approx(9.874, abs=5e-4)
    # just below, the fundamental falls towards zero; at and past, a clear error
    f_low = natural_frequencies(rig.replace(T0=T0 * (1 - 1e-6)), 1)[0]
    assert 0 < f_low < 0.01 * natural_frequencies(rig.replace(T0=1.0), 1)[0]
    for T in (T0, 1.2 * T0, 100.0):
        with pytest.raises(BucklingError, match="buckl"):
            natural_frequencies(rig.replace(T0=T), 5)


def test_hub_spring_buckling_is_lower_and_matches_fe():
    rig = PAPER_RIG.replace(k_hub=2.0)
    P = critical_load(rig, 0.0)
    assert P < critical_load(PAPER_RIG, 0.0)
    # the FE model's static stiffness changes sign at the same load
    from cablelink.solver.fem import assemble
    for factor, sign in ((0.999, 1), (1.001, -1)):
        K = assemble(rig, 80, cables=False, axial_load=factor * P).K
        assert np.sign(np.linalg.eigvalsh(K)[0]) == sign


# ---------------------------------------------------------------- effects vs FE


EFFECTS = {
    "paper": lambda r, rng: r,
    "hub_compliance": lambda r, rng: r.replace(k_hub=rng.uniform(0.5, 50.0)),
    "cable_pretension": lambda r, rng: r.replace(T0=rng.uniform(0.05, 0.8) * buckling_pretension(r)[0]),
    "payload_offset": lambda r, rng: r.replace(e=rng.uniform(-0.05, 0.1)),
    "all_three": lambda r, rng: EFFECTS["cable_pretension"](
        EFFECTS["payload_offset"](EFFECTS["hub_compliance"](r, rng), rng), rng),
}


@pytest.mark.parametrize("effect", list(EFFECTS))
@pytest.mark.parametrize("cables", [False, True])
def test_exact_solver_agrees_with_fe_to_1e_7(effect, cables):
    # The seed from crc32, not hash(): str hashes change with every interpreter (PYTHONHASHSEED), and
    # 1 run in 8 drew a heavy-payload rig where the 240-element FE itself was off by 1.1e-7.
    # 160 elements: the FE's discretisation error falls as h^4 and its round-off (the low modes of a
    # stiffness matrix conditioned like h^-4) grows; over 600 rigs of this generator, each effect, with
    # and without cables, FE vs exact was at most 9.3e-8 at 120 elements, 3.0e-8 at 160, 3.7e-8 at
    # 200, 2.2e-7 at 240.
    for rig, rng in random_rigs(zlib.crc32(effect.encode()) % 1000 + cables, 3):
        rig = EFFECTS[effect](rig, rng).replace(cables=cables)
        exact = natural_frequencies(rig, 5)
        fe = fe_frequencies(rig, 5, n_elements=160)
        np.testing.assert_allclose(exact, fe, rtol=1e-7, err_msg=str(rig))


def test_fe_converges_at_h4():
    rig = PAPER_RIG.replace(k_hub=20.0, T0=1.0, e=0.02)
    exact = natural_frequencies(rig, 3)
    ns = np.array([8, 16, 32])
    err = np.array([np.abs(fe_frequencies(rig, 3, n) - exact) / exact for n in ns])   # (n, modes)
    rates = np.log2(err[:-1] / err[1:])
    # Hermite cubics: frequency error O(h^4)
    assert np.all((rates > 3.8) & (rates < 4.2)), rates


def _prints_as(value: float, printed: str) -> bool:
    """``value`` rounded to the printed places gives ``printed``, directly or (steel with cables, mode 5:
    60.284988 printed 60.29) via the paper's one-more-digit value rounded half up."""
    decimals = len(printed.split(".")[1])
    double = str(Decimal(f"{value:.{decimals + 1}f}").quantize(Decimal(printed), rounding=ROUND_HALF_UP))
    return printed in (f"{value:.{decimals}f}", double)


@pytest.mark.parametrize("cables", [False, True])
def test_each_effect_set_to_zero_gives_table_2(cables):
    """A rig carrying all three effects (k_hub 20 N m/rad, T0 1 N, e 2 cm), each set back to its zero:
    Table 2 to every printed digit, while the rig with any one effect left on misses it; and each
    effect's limit is approached at its rate: k_hub -> inf as 1/k_hub, e -> 0 as e (the FE model of
    the same rigs, which shares no code with the exact solver, agrees)."""
    steel = load_scenario("tang2021-steel").rig.replace(cables=cables)
    loaded = steel.replace(k_hub=20.0, T0=1.0, e=0.02)
    zero = {"k_hub": math.inf, "T0": 0.0, "e": 0.0}
    table = _printed_table("steel")
    off = loaded.replace(**zero)
    f = natural_frequencies(off, 5)
    assert all(_prints_as(f[m - 1], table[cables, m]) for m in range(1, 6)), f
    for name in zero:
        if name == "T0" and not cables:
            continue                                  # no cables, no pretension
        one_left = loaded.replace(**{n: v for n, v in zero.items() if n != name})
        f1 = natural_frequencies(one_left, 5)
        assert not all(_prints_as(f1[m - 1], table[cables, m]) for m in range(1, 6)), (name, f1)
        np.testing.assert_allclose(f1, fe_frequencies(one_left, 5, n_elements=160), rtol=1e-7)
    for name, values in (("k_hub", (1e5, 1e6)), ("e", (1e-4, 1e-5))):
        d = [natural_frequencies(off.replace(**{name: v}), 5) - f for v in values]
        np.testing.assert_allclose(d[0] / d[1], 10.0, rtol=0.02, err_msg=name)
    if cables:
        # T0 -> 0+ keeps both cables taut: the limit is Table 2's rig with twice the cable spring (Eq. 6 for
        # each cable), not T0 = 0's, approached as T0 (the discontinuity of tip_spring_and_axial_load)
        both_taut = natural_frequencies(off.replace(k=2 * off.k), 5)
        d = [natural_frequencies(off.replace(T0=v), 5) - both_taut for v in (1e-3, 1e-4)]
        np.testing.assert_allclose(d[0] / d[1], 10.0, rtol=0.02, err_msg="T0")
        assert np.all(np.abs(both_taut - f) > 1e3 * np.abs(d[1]))       # the jump is real, not rounding


# ---------------------------------------------------------------- counting


def test_wittrick_williams_count_matches_fe_count():
    """The count below any lam equals the number of FE frequencies below it."""
    rng = np.random.default_rng(7)
    for rig, _ in random_rigs(11, 4):
        rig = rig.replace(k_hub=rng.uniform(1, 30), T0=0.3 * buckling_pretension(rig)[0], e=0.03)
        fe = fe_frequencies(rig, 12, n_elements=120)
        G = groups_of(rig)
        omega_scale = G.omega_scale[0]
        lam_fe = np.sqrt(2 * np.pi * fe / omega_scale)
        probes = np.sort(rng.uniform(0.2, lam_fe[-1] * 0.98, 40))
        counts = eigen_count(probes, G.take((slice(None), None)))[0]
        expected = np.searchsorted(lam_fe, probes)
        assert np.array_equal(counts, expected)


def test_twenty_modes_in_order_none_missed():
    for rig in (PAPER_RIG, PAPER_RIG.replace(Jp=0.05, mp=0.5), PAPER_RIG.replace(k_hub=0.5, e=0.1)):
        f = natural_frequencies(rig, 20)
        assert np.all(np.diff(f) > 0)
        np.testing.assert_allclose(f, fe_frequencies(rig, 20, n_elements=400), rtol=2e-6)


def test_close_pair_of_roots_in_one_grid_cell():
    """Steel with cables at k = 1000 N/m: the two lowest roots (lam 2.355, 3.062) lie in one cell of
    the coarse grid (2.31, 3.08), so its sign changes miss both; the finer grid must find them."""
    rig = load_scenario("tang2021-steel").rig.replace(k=1000.0)
    fe = fe_frequencies(rig, 5, n_elements=160)
    lam_fe = np.sqrt(2 * np.pi * fe / groups_of(rig).omega_scale[0])
    assert 2.3121 < lam_fe[0] < lam_fe[1] < 3.0828
    np.testing.assert_allclose(natural_frequencies(rig, 5), fe, rtol=1e-7)


def test_sweep_equals_single_configurations():
    values = np.linspace(0, 10000, 7)
    s = sweep(PAPER_RIG, "k", values)
    for v, row in zip(values, s.with_cables_hz):
        np.testing.assert_allclose(row, natural_frequencies(PAPER_RIG.replace(k=v), 5, cables=True), rtol=1e-13)
    s = sweep(PAPER_RIG, "Gamma_p", [0.0, 0.5, 1.0], modes=3)
    for v, row in zip([0.0, 0.5, 1.0], s.without_cables_hz):
        rig = PAPER_RIG.replace(Jp=v * 0.164 * 0.6**3)
        np.testing.assert_allclose(row, natural_frequencies(rig, 3, cables=False), rtol=1e-13)


# ---------------------------------------------------------------- mode shapes


def test_mode_shapes_match_fe_eigenvectors_and_are_mass_orthonormal():
    from scipy.linalg import eigh

    from cablelink.solver.fem import assemble

    rig = PAPER_RIG.replace(k_hub=15.0, e=0.02, T0=0.5)
    shapes = mode_shapes(rig, 4)
    model = assemble(rig, 120)
    w2, vec = eigh(model.K, model.M, subset_by_index=[0, 3])
    defl = model.dofs % 2 == 0
    nodes = model.nodes[model.dofs[defl] // 2]
    ours = shapes(nodes)
    for i in range(4):
        v = vec[defl, i] * np.sign(vec[model.tip_index, i]) * np.sign(ours[i, -1])
        np.testing.assert_allclose(ours[i], v, atol=2e-5 * np.max(np.abs(v)))
    # mass orthonormality with the payload's share, by independent quadrature
    s = np.linspace(0, rig.L, 4001)
    psi = shapes(s)
    tip_v, tip_r = shapes.tip()
    a = tip_v + rig.e * tip_r
    Mmat = rig.rho * np.trapezoid(psi[:, None, :] * psi[None, :, :], s, axis=-1) \
        + rig.mp * np.outer(a, a) + rig.Jp * np.outer(tip_r, tip_r)
    np.testing.assert_allclose(Mmat, np.eye(4), atol=1e-6)


# ---------------------------------------------------------------- parameters


@pytest.mark.parametrize("field, value, message", [
    ("EI", -1.0, "must be > 0"), ("rho", float("nan"), "NaN"), ("L", float("inf"), "finite"),
    ("mp", -0.1, ">= 0"), ("k_hub", 0.0, "> 0"), ("T0", -1.0, ">= 0"), ("e", float("nan"), "NaN"),
    ("cables", 1, "true or false"), ("EI", "abc", "number"),
])
def test_rig_validation_names_the_parameter(field, value, message):
    with pytest.raises(ParameterError, match=message) as info:
        PAPER_RIG.replace(**{field: value})
    assert info.value.name == field


def test_modes_out_of_range():
    for modes in (0, -1, 201):
        with pytest.raises(ParameterError) as info:
            natural_frequencies(PAPER_RIG, modes)
        assert info.value.name == "modes"


def test_bisection_on_the_count_alone_finds_the_same_roots(monkeypatch):
    """Force every configuration through the fallback (a grid too coarse to bracket)."""
    import cablelink.solver.frequency_equation as feq

    monkeypatch.setattr(feq, "_GRID_STEP", 40.0)
    for rig, rng in random_rigs(5, 3):
        rig = rig.replace(k_hub=rng.uniform(1, 30), e=0.02)
        G = groups_of(rig)
        lam = feq.eigenvalues(G, 6)[0]
        hz = lam**2 * G.omega_scale[0] / (2 * np.pi)
        np.testing.assert_allclose(hz, fe_frequencies(rig, 6, n_elements=240), rtol=1e-7)


@pytest.mark.parametrize("T0", [1e-15, 1e-20, 1e-100, 5e-324])
def test_a_vanishing_pretension_is_the_limit_of_small_ones_not_a_crash(T0):
    """Both cables taut at a pretension too small for the count at rest to resolve (its elimination met a
    pivot of exactly 0 from P L^2/EI ~ 1e-15 down; the API's fuzzing found T0 = 5e-324 a 500): the frequencies are
    the limit of T0 -> 0+ (T0 = 1e-9 N, resolved by the count: continuous within 1e-8), on a soft hub too; on a hub
    too free for the check to resolve, a refusal naming T0, never a ZeroDivisionError."""
    from cablelink.solver.frequency_equation import SolverError

    for extra in ({}, {"D": 0.0}, {"k_hub": 40.0}):
        tiny = natural_frequencies(Rig(T0=T0, **extra), 4)
        small = natural_frequencies(Rig(T0=1e-9, **extra), 4)
        assert np.all(np.abs(tiny / small - 1) < 1e-8), (extra, tiny, small)
    if T0 >= 1e-15:                             # resolved by the count, even on a free-like hub
        assert np.all(np.isfinite(natural_frequencies(Rig(T0=T0, k_hub=1e-12), 3)))
        return
    with pytest.raises(SolverError) as err:
        natural_frequencies(Rig(T0=T0, k_hub=1e-12), 3)
    assert err.value.name == "T0"


def test_a_lost_pivot_in_the_count_is_a_refusal_not_a_crash(monkeypatch):
    """The count's elimination meeting a pivot of exactly 0 (the API's fuzzing found segmented rigs with extreme
    ratios where it does) is a SolverError, the API's 422 ``solver_range``, not a ZeroDivisionError (a 500)."""
    import cablelink.solver.frequencies as freq
    from cablelink.solver.frequency_equation import SolverError

    def lost(*args, **kw):
        raise ZeroDivisionError("float division by zero")

    for name in ("eigenvalues_scalar", "layout_eigenvalues_scalar"):
        with monkeypatch.context() as m:
            m.setattr(freq, name, lost)
            with pytest.raises(SolverError) as err:
                natural_frequencies(Rig(m_s=0.01, s_m=0.3) if name.startswith("layout") else Rig(), 3)
            assert err.value.name == "params" and "full precision" in err.value.reason
