"""Identification benchmark: plain FFT peak (the paper's method) vs ours vs the Cramer-Rao bound.

The case of tests/solver/data/reference-figures.md: three modes (2.724,
6.935, 14.38 Hz; damping 0.02, 0.01, 0.005; amplitudes 1, 0.2, 0.05 mm),
200 Hz, white noise at 40 and 20 dB, 50 noise seeds, 10 s and 2 s records, a
laser offset of 50 mm. Relative errors, median / 95th percentile pooled over
the modes; the bound's row is the CRB standard deviation's median / 95th
percentile of |N(0, crb)|.

Scaling (issue 14): identification time against record length, 10^4 to
10^6 samples, two ways: a 25 s record sampled ever faster (400 Hz to 40 kHz:
the band of interest stays 0-40 Hz, so decimation does the work) and a
1650 Hz record ever longer (6 s to 606 s: the decay is over after ~30 s, the
rest is noise and hum). The record is the FE steel link's first four modes
(solver.synthetic.free_decay's truth, instrument_record) with a 50 Hz hum;
the error columns are the largest |f/f_true - 1| over the four modes and the
largest |f - f_true| in units of the reported standard error. The peer, when installed (``pip install
sdypy-EMA``, never a dependency of cablelink), is its LSCF
(``sdypy.EMA.Model``, ``get_poles`` to order 30 on the record's FFT in
0.2-40 Hz, then ``select_closest_poles`` at the true frequencies, window
2: a peer told the answer; its error is relative, over the modes it found). Times are one run each on the shared 2-core machine, BLAS
on one thread (``OPENBLAS_NUM_THREADS=1``: with the other sessions' load a
threaded BLAS is 10x slower).

Issue 23 (``--part set4``, ``--part peer``): a 4-record set of 20 s records at 4 kHz (80 000 samples each,
:func:`solver.synthetic.generate_set`, a hub spring hidden) through :func:`calibrate_manifest`, its CPU and
wall time and the identification's share; and the shared real record
(``/work/shared/realdata/usc-steel-cantilever``, the first 10 s after the hit at 1.105 s) identified by
``identify`` (fmax = 250 Hz, and the band found) beside sdypy-EMA's LSCF on the same segment's FFT, its
poles picked at the FFT's peaks (``scipy.signal.find_peaks``, prominence 2 % of the largest) as starting
values, polynomial orders to 30 and to 100 (its default): CPU seconds (``time.process_time``, warm: the
median of three runs, ours and the peer interleaved so both see the same load) and the ratio ours / peer. The peer is skipped, with a line, when not installed.

Run: ``python benchmarks/bench_identification.py [--seeds N] [--part accuracy|scaling|set4|peer|all]``.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cablelink.solver.identification import crb_damped_sinusoids, damped_sinusoids, fft_peak, identify  # noqa: E402

FS = 200.0
F = np.array([2.724, 6.935, 14.38])
Z = np.array([0.02, 0.01, 0.005])
A = np.array([1e-3, 2e-4, 5e-5])


def make(t, ph, snr_db, rng):
    wn = 2 * np.pi * F
    clean = damped_sinusoids(t, 0.05, Z * wn, wn * np.sqrt(1 - Z**2), A * np.cos(ph), -A * np.sin(ph))
    sigma = math.sqrt(np.mean((clean - clean.mean()) ** 2) / 10 ** (snr_db / 10))
    return clean + rng.normal(0, sigma, t.size), sigma


def pct(x):
    x = np.abs(np.asarray(x)).ravel() * 100
    return f"{np.median(x):.4g} / {np.percentile(x, 95):.4g} %"


def run(seeds: int):
    rows = []
    for duration in (10.0, 2.0):
        t = np.arange(int(duration * FS)) / FS
        for snr in (40.0, 20.0):
            rng = np.random.default_rng(int(snr + duration))
            ef, ez, of, oz, cf, cz = [], [], [], [], [], []
            t_fft = t_ours = 0.0
            missed = 0
            for _ in range(seeds):
                ph = rng.uniform(0, 2 * np.pi, 3)
                y, sigma = make(t, ph, snr, rng)
                t0 = time.perf_counter()
                f, z = fft_peak(t, y, 3, near=F)
                t_fft += time.perf_counter() - t0
                if f.size == 3:
                    ef.append(f / F - 1)
                    ez.append(z / Z - 1)
                t0 = time.perf_counter()
                ident = identify(t, y)
                t_ours += time.perf_counter() - t0
                m = ident.structural
                if len(m) == 3:
                    of.append(np.array([x.frequency_hz for x in m]) / F - 1)
                    oz.append(np.array([x.damping_ratio for x in m]) / Z - 1)
                else:
                    missed += 1
                sf, sz = crb_damped_sinusoids(t, 0.05, F, Z, A, ph, sigma)
                cf.append(rng.normal(0, sf) / F)
                cz.append(rng.normal(0, sz) / Z)
            rows.append((f"{duration:g} s, {snr:g} dB", "FFT peak, half-power", pct(ef), pct(ez), f"{1e3 * t_fft / seeds:.2f}", ""))
            rows.append(("", "matrix pencil + NLS (ours)", pct(of), pct(oz), f"{1e3 * t_ours / seeds:.1f}",
                         f"{missed} missed" if missed else ""))
            rows.append(("", "Cramer-Rao bound", pct(cf), pct(cz), "", ""))
            # ratio of RMS errors to the bound (frequency, per mode)
            rms_ours = np.sqrt(np.mean(np.square(of), axis=0))
            rms_crb = np.sqrt(np.mean(np.square(cf), axis=0))
            rows.append(("", "ours / bound (rms f, per mode)", " ".join(f"{r:.2f}" for r in rms_ours / rms_crb), "", "", ""))
    head = ("case", "method", "f: median / 95th", "zeta: median / 95th", "ms", "")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths))
    print(line(head))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print(line(r))


def _peer_lscf(t, y, f_true):
    """sdypy-EMA's LSCF poles on the record's FFT (the tap is an impulse: the spectrum is an FRF's shape)."""
    import warnings

    import sdypy.EMA as ema

    dt = float(t[1] - t[0])
    Y = np.fft.rfft(y - y.mean())
    f = np.fft.rfftfreq(y.size, dt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = ema.Model(frf=Y[None, :], freq=f, lower=0.2, upper=40.0, pol_order_high=30, frf_form="receptance")
        model.get_poles(show_progress=False)
        model.select_closest_poles(list(f_true), f_window=2)
    return np.array(model.nat_freq)


def scaling():
    from cablelink.solver.parameters import Rig
    from cablelink.solver.synthetic import free_decay, instrument_record

    try:
        import sdypy.EMA  # noqa: F401
        have_peer = True
    except ImportError:
        have_peer = False
    info = free_decay(Rig(cables=False), duration=1.0, fs=2000.0, zeta=[0.01, 0.008, 0.006, 0.005], rng=1,
                      max_modes=4)[2]
    f_true = info["frequencies_hz"]
    cases = [("25 s, fs rising", 25.0, fs) for fs in (400.0, 1200.0, 4000.0, 12000.0, 40000.0)]
    cases += [("1650 Hz, longer", d, 1650.0) for d in (6.0, 18.0, 60.0, 180.0, 606.0)]
    identify(*instrument_record(info, duration=2.0, fs=12000.0, rng=0)[:2])   # imports (scipy.signal...) and first calls
    rows = []
    for label, duration, fs in cases:
        t, y, _ = instrument_record(info, duration=duration, fs=fs, offset=0.05, rng=7, hum=[(50.0, 2e-5, 0.3)])
        t0 = time.perf_counter()
        ident = identify(t, y)
        ours = time.perf_counter() - t0
        m = ident.structural
        f = np.array([x.frequency_hz for x in m])
        se = np.array([x.frequency_se_hz for x in m])
        if f.size:
            j = [int(np.argmin(np.abs(f - ft))) for ft in f_true]
            err = max(abs(f[k] - ft) / se[k] for k, ft in zip(j, f_true))
            rel = max(abs(f[k] / ft - 1) for k, ft in zip(j, f_true))
        else:
            err = rel = math.inf
        peer_t, peer_err = "", ""
        if have_peer:
            t0 = time.perf_counter()
            try:
                fp = _peer_lscf(t, y, f_true)
                peer_t = f"{time.perf_counter() - t0:.2f}"
                found = np.abs(fp / f_true - 1) < 0.01
                peer_err = (f"{100 * np.max(np.abs(fp[found] / f_true[found] - 1)):.2g} % ({found.sum()} of 4)"
                            if found.any() else "none found")
            except Exception as err_peer:  # the peer's failure is a result, not a crash of the benchmark
                peer_t, peer_err = "failed", type(err_peer).__name__
        rows.append((label, f"{t.size:,}", f"{fs:g}", f"{duration:g}", f"{ours:.2f}", f"{ident.decimation}",
                     f"{len(m)} + {len(ident.interference)} hum", f"{100 * rel:.2g} %", f"{err:.2g}", peer_t, peer_err))
    head = ("series", "samples", "fs [Hz]", "T [s]", "ours [s]", "decimation", "modes + flagged", "max |err|",
            "max |err|/se", "LSCF [s]", "LSCF max |err|")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths))
    print(line(head))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print(line(r))


REAL = Path("/work/shared/realdata/usc-steel-cantilever/usc_beam_raw_full.csv")


def set4():
    """Four 20 s records at 4 kHz (80 000 samples each) calibrated: CPU and wall seconds, identification's share."""
    import tempfile

    import cablelink.solver.identification as ident_module
    from cablelink.solver.calibration import calibrate_manifest
    from cablelink.solver.synthetic import generate_set

    spent = {"identify": 0.0}
    inner = ident_module.identify

    def timed_identify(*a, **k):
        c0 = time.process_time()
        try:
            return inner(*a, **k)
        finally:
            spent["identify"] += time.process_time() - c0

    with tempfile.TemporaryDirectory() as folder:
        made = generate_set(folder, "hub_compliance", seed=3, duration=20.0, fs=4000.0, value={"k_hub": 8.0})
        ident_module.identify = timed_identify
        try:
            c0, w0 = time.process_time(), time.perf_counter()
            answer = calibrate_manifest(made.manifest)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        finally:
            ident_module.identify = inner
    n = [r["identification"]["n_samples"] * r["identification"]["decimation"] for r in answer["records"]]
    print(f"4-record set, {', '.join(f'{x:,}' for x in n)} samples: calibrated in {wall:.1f} s wall, "
          f"{cpu:.1f} s CPU, identification {spent['identify']:.1f} s CPU (load {os.getloadavg()[0]:.1f}); "
          f"effect {answer['effect']}, k_hub {answer['parameters'].get('k_hub', float('nan')):.3f} (truth 8)")
    # a broadband record: an accelerometer's 80 000 samples whose band is found high (little decimation)
    from cablelink.solver.parameters import Rig
    from cablelink.solver.synthetic import free_decay, instrument_record

    info = free_decay(Rig(cables=False), duration=1.0, fs=4000.0, zeta=0.004, rng=1, max_modes=8)[2]
    t, y, truth = instrument_record(info, duration=20.0, fs=4000.0, quantity="acceleration", rng=2,
                                    hum=[(50.0, 0.02, 0.3)])
    c0 = time.process_time()
    ident = identify(t, y, quantity="acceleration")
    sec = time.process_time() - c0
    f = np.array([m.frequency_hz for m in ident.structural])
    found = sum(bool(f.size) and np.min(np.abs(f / ft - 1)) < 1e-3 for ft in truth["frequencies_hz"])
    print(f"one acceleration record, {t.size:,} samples, band found {ident.band_hz[1]:.0f} Hz, decimation "
          f"{ident.decimation}: identified in {sec:.1f} s CPU, {found} of {len(truth['frequencies_hz'])} FE modes "
          f"within 0.1 %, {len(ident.interference)} line(s) flagged (load {os.getloadavg()[0]:.1f})")


def _peer_on_segment(t, y, upper, order):
    """sdypy-EMA's LSCF on the segment's FFT, poles picked at the FFT's peaks: ``(freqs, zetas)``."""
    import warnings

    import sdypy.EMA as ema
    from scipy.signal import find_peaks

    Y = np.fft.rfft(y - y.mean())
    f = np.fft.rfftfreq(y.size, float(np.median(np.diff(t))))
    mag = np.abs(Y) * ((f > 2.0) & (f < upper))
    peaks, _ = find_peaks(mag, prominence=0.02 * mag.max(), distance=20)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = ema.Model(frf=Y[None, :], freq=f, lower=2.0, upper=upper, pol_order_high=order,
                          frf_form="accelerance")
        model.get_poles(show_progress=False)
        model.select_closest_poles(list(f[peaks]), f_window=2)
    return np.array(model.nat_freq), np.array(model.nat_xi)


def peer(repeats: int = 3):
    """The shared real record: ours against sdypy-EMA's LSCF, CPU seconds and the ratio.

    Ours and the peer run interleaved (each repeat runs every configuration once, in turn), so both see the
    same load; each time is the median over ``repeats`` warm runs (``time.process_time``).
    """
    if not REAL.exists():
        print(f"peer comparison skipped: {REAL} not found")
        return
    d = np.loadtxt(REAL, delimiter=",", skiprows=2)
    i0, i1 = np.searchsorted(d[:, 0], [1.105, 11.105])
    t, y = d[i0:i1, 0], d[i0:i1, 1]
    try:
        import sdypy.EMA  # noqa: F401
        have_peer = True
    except ImportError:
        have_peer = False
    runs = {("ours", "fmax = 250 Hz"): lambda: identify(t, y, quantity="acceleration", fmax=250.0),
            ("ours", "band found"): lambda: identify(t, y, quantity="acceleration"),
            ("ours", "band found, bands apart"): lambda: identify(t, y, quantity="acceleration", bands_apart=True)}
    if have_peer:
        for order in (30, 100):
            runs[("peer", f"orders to {order}")] = lambda order=order: _peer_on_segment(t, y, 250.0, order)
    for fn in runs.values():
        fn()                                  # imports and first calls
    times: dict = {key: [] for key in runs}
    out: dict = {}
    for _ in range(repeats):
        for key, fn in runs.items():
            c0 = time.process_time()
            out[key] = fn()
            times[key].append(time.process_time() - c0)
    sec = {key: float(np.median(v)) for key, v in times.items()}
    print(f"median CPU seconds of {repeats} interleaved warm runs (load {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores)")
    for key in runs:
        if key[0] != "ours":
            continue
        ident = out[key]
        modes = "; ".join(f"{m.frequency_hz:.4f} +- {m.frequency_se_hz:.2g} Hz, zeta {100 * m.damping_ratio:.3f} %"
                          + (" (amplitude-dependent)" if m.amplitude_dependent else "")
                          + (f" [{m.interference}]" if m.interference else "")
                          + (f" [{m.harmonic_order} x {ident.modes[m.harmonic_of].frequency_hz:.2f} Hz]"
                             if m.harmonic_of is not None else "")
                          for m in ident.modes if m.frequency_hz < 250)
        listed = [r["frequency_hz"] for r in ident.rejected if r.get("peak_to_floor") is not None]
        print(f"ours, {key[1]} ({ident.band_hz[1]:.0f} Hz): {sec[key]:.3f} s CPU; below 250 Hz: {modes}; "
              f"residual peaks listed: {', '.join(f'{f:.1f}' for f in listed) or 'none'} Hz")
    if not have_peer:
        print("peer skipped: sdypy-EMA is not installed (pip install sdypy-EMA; a benchmark peer, not a dependency)")
        return
    for key in runs:
        if key[0] != "peer":
            continue
        fp, zp = out[key]
        print(f"sdypy-EMA LSCF, {key[1]}: {sec[key]:.3f} s CPU; "
              + ", ".join(f"{a:.4f} Hz ({100 * b:.2f} %)" for a, b in zip(fp, zp)))
        for ours_key in runs:
            if ours_key[0] == "ours":
                print(f"  ratio ours ({ours_key[1]}) / peer ({key[1]}): {sec[ours_key] / sec[key]:.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--part", choices=("accuracy", "scaling", "set4", "peer", "all"), default="all")
    a = ap.parse_args()
    if a.part in ("accuracy", "all"):
        run(a.seeds)
        print()
    if a.part in ("scaling", "all"):
        scaling()
        print()
    if a.part in ("peer", "all"):
        peer()
        print()
    if a.part in ("set4", "all"):
        set4()
