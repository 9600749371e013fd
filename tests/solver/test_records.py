"""Issue 14: records as real instruments write them, against truths the identification did not compute.

The truth of each record is what the generator put in (solver.synthetic):
the FE model's natural frequencies and tip amplitudes (free_decay's info),
evaluated in closed form at the true sample times by instrument_record,
and for the nonlinear fundamental a Duffing oscillator integrated by
solve_ivp whose small-amplitude frequency and backbone slope are known in
closed form. "Unchanged against the clean record" compares with the
identification of the same decay without the instrument's defect.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from logger_records import FS, modal_truth, record

from cablelink.solver.calibration import measured_records
from cablelink.solver.identification import identify
from cablelink.solver.parameters import ParameterError
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import instrument_record, nonlinear_decay, write_csv, write_lvm


@pytest.fixture(scope="module")
def info():
    """Modal truth of the steel link without cables (tests/logger_records.py)."""
    return modal_truth()


def structural(ident):
    return np.array([m.frequency_hz for m in ident.structural]), np.array([m.frequency_se_hz for m in ident.structural])


def assert_truth(ident, truth_hz, k=4.0):
    """Each true frequency found once, within k standard errors, and nothing else structural."""
    f, se = structural(ident)
    assert f.size == len(truth_hz), (f, truth_hz)
    for ft in truth_hz:
        j = int(np.argmin(np.abs(f - ft)))
        assert abs(f[j] - ft) < k * se[j], (f[j], ft, se[j])


def assert_same_as(ident, clean, k=4.0):
    f, se = structural(ident)
    f0, se0 = structural(clean)
    assert f.size == f0.size
    assert np.all(np.abs(f - f0) < k * np.hypot(se, se0)), (f - f0) / np.hypot(se, se0)


def _manifest(folder, file, extra=""):
    (folder / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
                                   f'file = "{file}"\ncables = false\n{extra}')
    return folder / "m.toml"


# ------------------------------------------------------------------ time columns


def test_time_column_rounded_to_1us_gives_the_true_step(tmp_path, info):
    t, y, truth = record(info, time_resolution_s=1e-6)
    write_csv(tmp_path / "r.csv", t, y)                    # printed to 1 us, as the logger does
    rec = load_manifest(_manifest(tmp_path, "r.csv")).records[0]
    steps = np.diff(rec.time_s)
    assert set(np.round(steps * 1e6).astype(int)) == {605, 606}
    median_bias = abs(np.median(steps) * FS - 1)
    assert median_bias > 5e-4                              # what rebuilding from one step would cost
    tb = rec.time_base
    assert abs(tb.step_s * FS - 1) < 1e-7
    # rounding to 1 us: deviations uniform on +-0.5 us, rms 1/sqrt(12) us
    assert abs(tb.jitter_rms_s / (1e-6 / math.sqrt(12)) - 1) < 0.1
    assert tb.jitter_max_s <= 0.5e-6 + 1e-9
    ident = measured_records(load_manifest(_manifest(tmp_path, "r.csv")))[0].identification
    assert_truth(ident, truth["frequencies_hz"])
    f1 = ident.structural[0].frequency_hz
    assert abs(f1 / truth["frequencies_hz"][0] - 1) < 0.02 * median_bias


def test_time_base_json_names_the_fitted_start_and_step_of_a_late_started_clock():
    """The conventions' time_base keys; t0_s the least-squares start of a clock that began at 12.5 s."""
    from cablelink.solver.timebase import fit_time_base

    rng = np.random.default_rng(4)
    t = 12.5 + np.arange(3000) / FS + rng.uniform(-0.5e-6, 0.5e-6, 3000)     # 1 us rounding noise
    tb = fit_time_base(t).to_json()
    assert {"t0_s", "step_s", "step_se_s", "fs_hz", "jitter_rms_us", "jitter_max_us", "jitter_rms_pct",
            "jitter_max_pct", "step_rms_pct", "step_max_pct", "drift_ppm", "wander_max_steps"} == set(tb)
    assert abs(tb["t0_s"] - 12.5) < 1e-7 and abs(tb["step_s"] * FS - 1) < 1e-7


def test_jittered_microcontroller_stamps(tmp_path, info):
    t, y, truth = record(info, jitter_pct=2.0, time_resolution_s=1e-6)
    write_csv(tmp_path / "r.csv", t, y)
    rec = load_manifest(_manifest(tmp_path, "r.csv")).records[0]
    assert abs(rec.time_base.jitter_rms_pct / 2.0 - 1) < 0.1
    assert abs(rec.time_base.step_s * FS - 1) < 1e-6
    ident = identify(rec.time_s, rec.tip_m)
    assert ident.time_base.jitter_max_pct < 7.0
    assert_truth(ident, truth["frequencies_hz"])
    # read at the stamps (not as if uniform), the answer is the clean record's
    clean = identify(*record(info)[:2])
    assert_same_as(ident, clean)


# ------------------------------------------------------------------ what the sensor measures


@pytest.mark.parametrize("quantity", ["acceleration", "velocity"])
def test_sensor_quantity_same_poles_displacement_amplitudes(info, quantity):
    t, y, truth = record(info, quantity=quantity)
    ident = identify(t, y, quantity=quantity)
    assert ident.quantity == quantity
    assert_truth(ident, truth["frequencies_hz"])
    for m in ident.structural:
        j = int(np.argmin(np.abs(truth["frequencies_hz"] - m.frequency_hz)))
        # the tip's displacement amplitude, from an accelerometer: A_acc / omega_n^2 (velocity: / omega_n)
        assert abs(m.amplitude - abs(truth["tip_amplitudes_m"][j])) < 5 * m.amplitude_se + 0.01 * m.amplitude
    # read as displacement, the same record's amplitudes are omega_n (or omega_n^2) times larger
    raw = identify(t, y)
    w = 2 * math.pi * raw.structural[-1].frequency_hz
    ratio = raw.structural[-1].amplitude / ident.structural[-1].amplitude
    assert abs(ratio / (w if quantity == "velocity" else w * w) - 1) < 1e-6


def test_mains_hum_and_undamped_lines_are_interference(info):
    hum = [(50.0, 2e-5, 0.3), (60.0, 2e-5, 1.0), (120.0, 1e-5, 0.2), (150.0, 1e-5, 2.0), (77.7, 1e-5, 0.0)]
    t, y, truth = record(info, hum=hum)
    ident = identify(t, y)
    assert_truth(ident, truth["frequencies_hz"])
    flagged = sorted(m.frequency_hz for m in ident.interference)
    assert np.allclose(flagged, [50.0, 60.0, 77.7, 120.0, 150.0], atol=0.01), flagged
    why = {round(m.frequency_hz): m.interference for m in ident.interference}
    assert "mains" in why[120] and "2 x 60 Hz" in why[120] and "3 x 50 Hz" in why[150]
    assert why[78] == "undamped line"
    assert ident.to_json()["interference_hz"] == [m.frequency_hz for m in ident.interference]
    assert_same_as(ident, identify(*record(info)[:2]))
    # a damped mode at the mains frequency is a mode
    t, y, truth = record(info, extra_modes=[(50.1, 0.003, 5e-5)])
    ident = identify(t, y)
    assert not ident.interference
    assert_truth(ident, truth["frequencies_hz"])


def test_record_that_starts_before_the_tap(info):
    t, y, truth = record(info, pre_tap_s=2.0, duration=14.0)
    ident = identify(t, y)
    assert 2.0 <= ident.tap_s < 2.0 + 0.3
    assert_truth(ident, truth["frequencies_hz"])
    # the same decay recorded from the tap on
    clean = identify(*record(info, duration=12.0)[:2])
    assert_same_as(ident, clean)
    # without the search the quiet 2 s are fitted as part of a free decay, and the first mode is lost or wrong
    blind = identify(t, y, find_start=False)
    f, se = structural(blind)
    assert f.size == 0 or abs(f[0] - truth["frequencies_hz"][0]) > 4 * se[0]


def test_records_that_start_at_the_tap_are_not_cut(info):
    """A decay from a zero crossing (the tap) or from any phase: no quiet stretch, nothing skipped."""
    from test_identification import _noisy

    assert identify(*record(info)[:2]).tap_s is None
    t = np.arange(400) / 200.0
    rng = np.random.default_rng(8)
    for _ in range(40):
        y, _, _ = _noisy(t, 20.0, rng)
        assert identify(t, y).tap_s is None


def test_window_keys(info):
    t, y, truth = record(info, pre_tap_s=2.0, duration=14.0)
    ident = identify(t, y, t_start=2.3, t_end=12.0)
    assert ident.tap_s is None and abs(ident.window_s[0] - 2.3) < 1 / FS and abs(ident.window_s[1] - 12.0) < 1 / FS
    assert_truth(ident, truth["frequencies_hz"])
    with pytest.raises(ParameterError) as err:
        identify(t, y, t_start=15.0)
    assert err.value.name == "t_start"


# ------------------------------------------------------------------ long records, extra modes


def test_extra_torsion_mode_and_decimation_of_a_long_record(info):
    """100 000 samples at 8 kHz: decimated to the band of interest, the 192 Hz mode the model lacks found."""
    t, y, truth = instrument_record(info, duration=12.5, fs=8000.0, offset=0.05, rng=4,
                                    extra_modes=[(192.0, 0.003, 1e-4)])
    ident = identify(t, y)
    assert ident.band_auto and ident.decimation >= 4 and ident.band_hz[1] > 192.0
    assert_truth(ident, truth["frequencies_hz"])
    assert any(abs(m.frequency_hz - 192.0) < 0.05 for m in ident.structural)


def test_25_s_record_at_1p65_khz(info):
    t, y, truth = instrument_record(info, duration=25.0, fs=1650.0, offset=0.05, rng=5,
                                    extra_modes=[(192.0, 0.003, 1e-4)], hum=[(50.0, 2e-5, 0.3)])
    assert t.size == 41250
    calls = []
    ident = identify(t, y, progress=lambda stage, frac: calls.append(frac))
    assert calls and calls[-1] == 1.0 and calls == sorted(calls)
    assert_truth(ident, truth["frequencies_hz"])
    assert [round(m.frequency_hz) for m in ident.interference] == [50]
    assert any(abs(m.frequency_hz - 192.0) < 0.05 for m in ident.structural)


def test_genuine_close_pair_is_kept_and_flagged():
    """Two linear modes 1.2 % apart (a link bending in two planes): not one amplitude-dependent mode."""
    info = {"frequencies_hz": [6.62, 6.70, 41.0], "damping_ratio": [0.004, 0.004, 0.006],
            "tip_amplitudes_m": [1e-3, 6e-4, 1e-4]}
    t, y, truth = instrument_record(info, duration=25.0, fs=1650.0, rng=2, snr_db=40.0)
    ident = identify(t, y)
    assert_truth(ident, truth["frequencies_hz"])
    a, b = ident.structural[:2]
    assert a.close_to_hz == (b.frequency_hz,) and b.close_to_hz == (a.frequency_hz,)
    assert not (a.amplitude_dependent or b.amplitude_dependent)


def test_band_and_max_modes_are_obeyed(info):
    t, y, truth = record(info)
    ident = identify(t, y, fmin=2.0, fmax=20.0)
    assert ident.band_hz == (2.0, 20.0) and not ident.band_auto
    assert_truth(ident, truth["frequencies_hz"][1:3])
    two = identify(t, y, max_modes=2)
    assert len(two.modes) == 2


def test_band_edge_component_with_implausible_damping_is_rejected(info):
    t, y, truth = record(info)
    wn = 2 * math.pi * 95.0
    y = y + 2e-3 * np.exp(-0.12 * wn * t) * np.sin(wn * math.sqrt(1 - 0.12**2) * t)
    ident = identify(t, y, fmax=100.0)
    assert_truth(ident, truth["frequencies_hz"])
    assert any(abs(r["frequency_hz"] - 95.0) < 0.5 and "band edge" in r["reason"] for r in ident.rejected), ident.rejected
    # inside a wider band the same component is not at its edge: kept
    wide = identify(t, y, fmax=400.0)
    assert any(abs(m.frequency_hz - 95.0) < 0.5 for m in wide.modes) and not wide.rejected


@pytest.mark.slow          # 5.3 s of CPU
def test_drop_and_refit_never_ends_empty():
    """A forced high order makes many noise components: the strong modes must survive the refits."""
    from test_identification import FREQS, _noisy

    t = np.arange(2000) / 200.0
    for seed in range(3):
        y, _, _ = _noisy(t, 30.0, np.random.default_rng(seed))
        ident = identify(t, y, order=40)
        f = np.array([m.frequency_hz for m in ident.structural])
        assert f.size == 3 and np.allclose(f, FREQS, rtol=1e-3), f


def test_stabilisation_diagram_holds_the_modes(info):
    t, y, truth = record(info)
    ident = identify(t, y)
    rows = ident.stabilisation
    assert rows and [r["order"] for r in rows] == sorted(r["order"] for r in rows)
    top = rows[-1]
    for ft in truth["frequencies_hz"]:
        hit = [fk for fk, st in zip(top["frequency_hz"], top["stable"]) if st and abs(fk / ft - 1) < 0.005]
        assert hit, (ft, top)
    # a mode is not stable at the first order it appears in: the flag compares orders
    assert not any(rows[0]["stable"])


# ------------------------------------------------------------------ nonlinear fundamental


@pytest.fixture(scope="module")
def softening():
    t, y, truth = nonlinear_decay(6.62, 0.004, shift_pct=-0.4, rng=1)
    return identify(t, y), truth


def test_softening_fundamental_is_one_mode_with_its_backbone(softening):
    ident, truth = softening
    near = [m for m in ident.structural if abs(m.frequency_hz / truth["f0_hz"] - 1) < 0.02]
    assert len(near) == 1, [m.frequency_hz for m in ident.structural]
    m = near[0]
    assert m.amplitude_dependent and len(m.merged_hz) >= 2
    assert_truth(ident, [truth["f0_hz"], *truth["higher_hz"]], k=3.0)
    bb = next(b for b in ident.backbone if b["mode"] == ident.modes.index(m))
    assert bb["amplitude_dependent"] and bb["n_segments"] >= 5
    # Duffing backbone, first order: f = f0 (1 + 3 k3 A^2 / (8 w0^2)), so df/d(A^2) = f0 s / A0^2
    slope = truth["f0_hz"] * truth["shift_pct"] / 100 / 1e-3**2
    assert abs(bb["slope_hz_per_m2"] / slope - 1) < 0.15, (bb["slope_hz_per_m2"], slope)
    assert abs(bb["f0_hz"] - truth["f0_hz"]) < 4 * bb["f0_se_hz"]


def test_constant_frequency_fit_of_a_nonlinear_rig_is_not_1e4_hz_certain(softening):
    ident, truth = softening
    m = next(m for m in ident.structural if abs(m.frequency_hz / truth["f0_hz"] - 1) < 0.02)
    # the frequency moves by 0.4 %: its standard error covers the spread between segments
    spread = np.ptp(next(b for b in ident.backbone if b["mode"] == ident.modes.index(m))["frequency_hz"])
    assert m.frequency_se_hz > 0.2 * spread and m.frequency_se_hz > 100 * m.frequency_se_fit_hz
    assert abs(m.frequency_hz - truth["f0_hz"]) < 2 * m.frequency_se_hz


def test_linear_rig_keeps_its_standard_errors():
    t, y, truth = nonlinear_decay(6.62, 0.004, shift_pct=0.0, rng=2)
    ident = identify(t, y)
    m = ident.structural[0]
    assert not m.amplitude_dependent and m.frequency_scatter_hz == 0.0
    assert m.frequency_se_hz == m.frequency_se_fit_hz
    assert abs(m.frequency_hz - truth["f0_hz"]) < 4 * m.frequency_se_hz


# ------------------------------------------------------------------ LabVIEW .lvm


def test_lvm_reads_as_the_csv(tmp_path, info):
    t, y, _ = record(info, quantity="acceleration")
    write_csv(tmp_path / "r.csv", t, y)
    write_lvm(tmp_path / "r.lvm", t, y)
    write_lvm(tmp_path / "nox.lvm", t, y, x_column=False)
    a = load_manifest(_manifest(tmp_path, "r.csv")).records[0]
    b = load_manifest(_manifest(tmp_path, "r.lvm")).records[0]
    c = load_manifest(_manifest(tmp_path, "nox.lvm")).records[0]
    assert np.array_equal(a.time_s, b.time_s)
    assert np.allclose(a.tip_m, b.tip_m, rtol=1e-9) and np.allclose(a.tip_m, c.tip_m, rtol=1e-9)
    # without X_Value the time comes from X0 and Delta_X (7 digits)
    assert abs((c.time_s[1] - c.time_s[0]) * FS - 1) < 1e-6


def test_lvm_with_decimal_comma(tmp_path):
    rows = [f"{0.005 * i:.6f}\t{1e-3 * math.exp(-0.2 * i * 0.005) * math.sin(2 * math.pi * 2.5 * i * 0.005):.9E}"
            for i in range(400)]
    head = ["LabVIEW Measurement\t", "Writer_Version\t2", "Separator\tTab", "Decimal_Separator\t,",
            "X_Columns\tOne", "***End_of_Header***\t", "Channels\t1", "Delta_X\t0,005", "***End_of_Header***\t",
            "X_Value\tUntitled\tComment"]
    (tmp_path / "c.lvm").write_text("\n".join(head + [r.replace(".", ",") for r in rows]) + "\n")
    from cablelink.solver.records import read_lvm_record

    t, y = read_lvm_record(tmp_path / "c.lvm")
    assert t.size == 400 and abs(t[-1] - 399 * 0.005) < 1e-12 and abs(y[1] - 1e-3 * math.exp(-0.001) *
                                                                       math.sin(2 * math.pi * 2.5 * 0.005)) < 1e-12


def test_loop_timed_clock_wandering_from_any_grid(info):
    """Steps of 1/fs with 3.6 % rms jitter: the stamps drift many steps from a grid, every step stays close."""
    t, y, truth = record(info, jitter_pct=3.6, loop_clock=True, duration=25.0)
    ident = identify(t, y)
    tb = ident.time_base
    assert tb.jitter_max_s > 1.0 * tb.step_s                 # far from any uniform grid
    assert abs(tb.step_rms_pct / 3.6 - 1) < 0.1
    assert_truth(ident, truth["frequencies_hz"])
