"""Synthetic free-decay records of a rig with one hidden effect, from the FE model.

The truth is :func:`solver.fem.assemble` (Hermite beam elements), never the
exact frequency equation the calibration fits with. A record is the modal
superposition of the FE eigenvectors after a tap (an impulse on the deflection
of one node along the link), with modal damping, read at the tip by a laser
with a constant offset and white noise at a given SNR, sampled at ``fs``.
Modes above 0.4 fs are left out (the laser's anti-alias filter).

:func:`generate_set` writes a manifest and its CSV (optionally UFF) files
for steel and copper links with and without cables, declared parameters
varied around Table 1, and returns the hidden effect and its value
*separately*: nothing of them is in the manifest or the files.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import eigh

from .buckling import buckling_pretension
from .errors import unknown_name
from .fem import assemble
from .parameters import MATERIALS, PAPER_EI_STEEL, Rig, paper_EI
from .records import RECORD_COLUMNS
from .stations import PointMass

__all__ = ["free_decay", "generate_set", "SyntheticSet", "HIDDEN_EFFECTS", "write_csv", "write_uff", "write_lvm",
           "tip_response", "instrument_record", "nonlinear_decay"]

HIDDEN_EFFECTS = ("none", "hub_compliance", "cable_pretension", "payload_offset", "payload_inertia", "cable_stiffness",
                  "point_mass", "hinge", "two_point_masses")
#: effects the calibration library does not have (issue 11): the truth is an FE layout
OUTSIDE_EFFECTS = ("tapered_link", "weak_band", "hub_compliance+tapered_link")
__all__ += ["OUTSIDE_EFFECTS", "truth_layout"]


def free_decay(rig: Rig, *, duration: float = 12.0, fs: float = 200.0, tap_position: float = 0.6,
               tip_amplitude: float = 1e-3, zeta=0.01, offset: float = 0.05, snr_db: float = 35.0,
               n_elements: int = 60, rng=None, max_modes: int = 8, layout=None):
    """``(t, y, info)``: the laser's tip reading after a tap at ``tap_position * L``.

    ``zeta`` is one damping ratio or one per mode. ``info`` has the FE natural
    frequencies, damping ratios and modal amplitudes at the tip. ``layout``
    (:class:`solver.link_layout.LinkLayout`) replaces the rig's uniform link.
    """
    rng = np.random.default_rng(rng)
    model = assemble(rig, n_elements, layout=layout)
    mu, phi = eigh(model.M, model.K)
    order = np.argsort(mu)[::-1]
    mu, phi = mu[order], phi[:, order]
    omega = 1.0 / np.sqrt(mu)
    # mass-normalise
    phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, model.M @ phi))
    keep = omega / (2 * math.pi) < 0.4 * fs
    keep[max_modes:] = False
    omega, phi = omega[keep], phi[:, keep]
    node = int(round(tap_position * n_elements))
    node = min(max(node, 1), n_elements)
    dof = int(np.flatnonzero(model.dofs == 2 * node)[0])
    tip = model.tip_index
    z = np.broadcast_to(np.asarray(zeta, float), omega.shape) if np.ndim(zeta) == 0 else np.asarray(zeta, float)[: omega.size]
    wd = omega * np.sqrt(1 - z**2)
    t = np.arange(int(round(duration * fs))) / fs
    # unit impulse: modal velocity phi_r[dof]
    amp = phi[tip] * phi[dof] / wd
    resp = (amp[None, :] * np.exp(-z * omega * t[:, None]) * np.sin(wd * t[:, None])).sum(axis=1)
    scale = tip_amplitude / max(np.max(np.abs(resp)), 1e-300)
    signal = resp * scale
    power = float(np.mean((signal - signal.mean()) ** 2))
    sigma = math.sqrt(power / 10 ** (snr_db / 10.0))
    y = offset + signal + rng.normal(0.0, sigma, t.size)
    info = {"frequencies_hz": omega / (2 * math.pi), "damping_ratio": z, "tip_amplitudes_m": amp * scale,
            "noise_sigma_m": sigma}
    return t, y, info


def write_csv(path, t, y, time_format: str = "{:.6f}"):
    lines = [",".join(RECORD_COLUMNS + ("laser_status",))]         # an extra column, as a laser logger writes
    lines += [f"{time_format.format(a)},{b:.9e},ok" for a, b in zip(t, y)]
    Path(path).write_text("\n".join(lines) + "\n")


def write_lvm(path, t, y, *, x_column: bool = True, channel: str = "Accel", header: bool = True,
              segment_header: bool = True):
    """A LabVIEW text measurement (writer version 2, one channel, tab separated).

    ``x_column``: an ``X_Value`` time column (``X_Columns One``) or none
    (``No``: time from ``X0`` and ``Delta_X`` only, printed to 7 digits as
    LabVIEW does). ``header=False`` writes the data rows alone (a file that
    lost its header); ``segment_header=False`` the file header, then the
    column names and the data (LabVIEW's one-header option).
    """
    t = np.asarray(t, float)
    rows = [f"{a:.6f}\t{b:.9E}" if x_column else f"{b:.9E}" for a, b in zip(t, y)]
    if not header:
        Path(path).write_text("\n".join(rows) + "\n")
        return
    dx = (t[-1] - t[0]) / max(t.size - 1, 1)
    head = ["LabVIEW Measurement\t", "Writer_Version\t2", "Reader_Version\t2", "Separator\tTab",
            "Decimal_Separator\t.", "Multi_Headings\tNo", f"X_Columns\t{'One' if x_column else 'No'}",
            "Time_Pref\tRelative", "Operator\tcablelink", "Date\t2026/12/16", "Time\t10:00:00.000",
            "***End_of_Header***\t", "\t", "Channels\t1\t", f"Samples\t{t.size}\t", "Date\t2026/12/16\t",
            "Time\t10:00:00.000\t", "X_Dimension\tTime\t", f"X0\t{t[0]:.16E}\t", f"Delta_X\t{dx:.7g}\t",
            "***End_of_Header***\t", ("X_Value\t" if x_column else "") + f"{channel}\tComment"]
    if not segment_header:
        head = head[:12] + head[-1:]
    Path(path).write_text("\n".join(head + rows) + "\n")


def write_uff(path, t, y, name="tip"):
    """Dataset 58, even abscissa (pyuff 2.5.8 needs ``abscissa_spacing=1``)."""
    import pyuff

    path = Path(path)
    if path.exists():
        path.unlink()
    data = {
        "type": 58, "func_type": 1, "rsp_node": 1, "rsp_dir": 2, "ref_node": 1, "ref_dir": 2,
        "abscissa_spacing": 1, "abscissa_min": float(t[0]), "abscissa_inc": float(t[1] - t[0]),
        "x": np.asarray(t, float), "data": np.asarray(y, float), "id1": name, "rsp_ent_name": "tip",
        "ref_ent_name": "tip", "abscissa_spec_data_type": 17, "ordinate_spec_data_type": 8,
        "orddenom_spec_data_type": 0,
    }
    pyuff.UFF(str(path)).write_sets([data], mode="add")


@dataclass
class SyntheticSet:
    manifest: Path
    effect: str
    parameters: dict
    records: list          # (name, declared Rig, true Rig, info)


def _declared(rng) -> dict:
    u = lambda a, b: float(rng.uniform(a, b))
    return {"EI": PAPER_EI_STEEL * u(0.9, 1.1), "rho": 0.164 * u(0.9, 1.1), "L": 0.6 * u(0.95, 1.05),
            "mp": 0.01 * u(0.8, 1.2), "Jp": 3.537e-3 * u(0.8, 1.2), "D": 0.1 * u(0.9, 1.1), "k": 3700 * u(0.8, 1.2)}


def _hidden(effect, rng, rigs) -> dict:
    if effect == "none":
        return {}
    if effect == "hub_compliance":
        EI, L = rigs[0].EI, rigs[0].L
        return {"k_hub": float(EI / L * rng.uniform(4.0, 20.0))}
    if effect == "cable_pretension":
        cr = min(buckling_pretension(r)[0] for r in rigs if r.cables)
        return {"T0": float(cr * rng.uniform(0.15, 0.6))}
    if effect == "payload_offset":
        return {"e": float(rng.choice([-1, 1]) * rng.uniform(0.03, 0.08))}
    if effect == "payload_inertia":
        return {"Jp": float(rigs[0].Jp * rng.uniform(0.3, 0.7))}
    if effect == "cable_stiffness":
        return {"k": float(rigs[0].k * rng.uniform(0.4, 0.8))}
    if effect == "point_mass":       # a sensor or a clamp: 4-12 g
        return {"m_s": float(rng.uniform(0.004, 0.012)), "s_m": float(rigs[0].L * rng.uniform(0.2, 0.9))}
    if effect == "two_point_masses":     # a sensor and a cable tie (issue 22): 8 g at 0.25 L and 5 g at 0.7 L
        L = rigs[0].L
        return {"m_s": 0.008, "s_m": 0.25 * L, "stations": (PointMass(0.7 * L, m=0.005),)}
    if effect == "hinge":            # a crack or a loose joint along the link
        EI, L = rigs[0].EI, rigs[0].L
        return {"k_s": float(EI / L * rng.uniform(5.0, 20.0)), "s_k": float(L * rng.uniform(0.1, 0.7))}
    if effect == "tapered_link":     # thickness falling linearly from hub to tip, same mean
        return {"taper": float(rng.uniform(0.3, 0.5))}
    if effect == "weak_band":        # a long band of the link with a third of its stiffness
        L = rigs[0].L
        return {"band_start": float(L * rng.uniform(0.15, 0.45)), "band_length": float(L * rng.uniform(0.2, 0.3)),
                "band_EI_factor": 1.0 / 3.0}
    if effect == "hub_compliance+tapered_link":
        return {**_hidden("hub_compliance", rng, rigs), **_hidden("tapered_link", rng, rigs)}
    raise unknown_name("effect", effect, HIDDEN_EFFECTS + OUTSIDE_EFFECTS, what="hidden effect")


_LAYOUT_KEYS = ("taper", "band_start", "band_length", "band_EI_factor")


def truth_layout(rig: Rig, hidden: dict):
    """The FE layout of the truth for the hidden effects outside the library, or None.

    * ``taper`` a: thickness ``t(s) = t_mean (1 + a (1/2 - s/L))``, so
      ``EI(s) = EI (t/t_mean)^3`` and ``rho(s) = rho t/t_mean`` (declared EI,
      rho are those of the mean thickness);
    * ``band_start``, ``band_length``, ``band_EI_factor``: a uniform band with
      ``EI x band_EI_factor`` (a weakened stretch, a long crack).
    """
    from .link_layout import Segment, layout_of

    if not any(k in hidden for k in _LAYOUT_KEYS):
        return None
    if "taper" in hidden:
        a, L, EI, rho = hidden["taper"], rig.L, rig.EI, rig.rho
        thickness = lambda s: 1.0 + a * (0.5 - np.asarray(s, float) / L)
        return layout_of(rig, EI_profile=lambda s: EI * thickness(s) ** 3, rho_profile=lambda s: rho * thickness(s))
    s0, b, f = hidden["band_start"], hidden["band_length"], hidden["band_EI_factor"]
    segs = (Segment(s0, rig.EI, rig.rho), Segment(b, rig.EI * f, rig.rho), Segment(rig.L - s0 - b, rig.EI, rig.rho))
    return layout_of(rig, segments=segs)


def generate_set(folder, effect: str = "none", *, seed=None, materials=("steel", "copper"), cables=(False, True),
                 duration: float = 12.0, fs: float = 200.0, snr_db: float = 35.0, uff: bool = False,
                 value: dict | None = None) -> SyntheticSet:
    """Write ``manifest.toml`` and one record per (material, cables) into ``folder``.

    The declared parameters (shared by every record, EI per material as the
    paper scales it) go in the manifest; the hidden effect's parameters
    (``value`` or drawn at random) are applied to the truth only: Rig
    fields (``k_hub``, ``m_s``, ``s_m`` ...) on the rig, the effects outside
    the calibration's library (:data:`OUTSIDE_EFFECTS`: ``taper``, a weak
    band) as an FE layout (:func:`truth_layout`).
    """
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    common = _declared(rng)
    EI_steel = common.pop("EI")
    records = []
    declared_rigs = []
    for mat in materials:
        EI = paper_EI(MATERIALS[mat].E, EI_steel)
        for c in cables:
            declared_rigs.append((mat, c, Rig(**common, EI=EI, cables=c)))
    hidden = dict(value) if value is not None else _hidden(effect, rng, [r for *_, r in declared_rigs])
    lines = ["# synthetic free-decay records (solver.synthetic, FE model)", f'title = "synthetic set, seed {seed}"',
             "", "[params]"]
    lines += [f"{k} = {v!r}" for k, v in common.items()]
    for mat, c, rig in declared_rigs:
        truth = rig.replace(**{k: v for k, v in hidden.items() if k not in _LAYOUT_KEYS})
        layout = truth_layout(truth, hidden)
        name = f"{mat}-{'cable' if c else 'nocable'}"
        zeta = rng.uniform(0.004, 0.02, 8) if not c else rng.uniform(0.008, 0.03, 8)
        t, y, info = free_decay(truth, duration=duration, fs=fs, tap_position=rng.uniform(0.35, 0.95),
                                tip_amplitude=rng.uniform(0.5e-3, 2e-3), zeta=np.sort(zeta)[::-1] * 0 + zeta,
                                offset=rng.uniform(-0.08, 0.08), snr_db=snr_db, rng=rng, layout=layout)
        fname = f"{name}.uff" if uff else f"{name}.csv"
        (write_uff if uff else write_csv)(folder / fname, t, y)
        lines += ["", "[[record]]", f'name = "{name}"', f'file = "{fname}"', f"cables = {'true' if c else 'false'}",
                  "[record.params]", f"EI = {rig.EI!r}"]
        records.append((name, rig, truth, info))
    manifest = folder / "manifest.toml"
    manifest.write_text("\n".join(lines) + "\n")
    return SyntheticSet(manifest=manifest, effect=effect, parameters=hidden, records=records)


# --------------------------------------------------------------------------
# records as instruments write them (issue 14): post-processing of a modal free decay


def tip_response(t, freqs_hz, zetas, amps_m, quantity: str = "displacement"):
    r"""Tip displacement, velocity or acceleration of ``sum_r A_r e^{-sigma_r t} sin(omega_dr t)`` (t >= 0).

    With ``sigma = zeta omega_n``, ``omega_d = omega_n sqrt(1 - zeta^2)``:
    velocity ``e^{-sigma t} (omega_d cos - sigma sin)``, acceleration
    ``e^{-sigma t} ((sigma^2 - omega_d^2) sin - 2 sigma omega_d cos)``
    (derivatives written out, not differenced). Zero for ``t < 0``.
    """
    t = np.asarray(t, float)[:, None]
    wn = 2 * math.pi * np.asarray(freqs_hz, float)
    z = np.asarray(zetas, float)
    sig, wd = z * wn, wn * np.sqrt(1 - z**2)
    e = np.exp(-sig * np.maximum(t, 0.0))
    s, c = np.sin(wd * t), np.cos(wd * t)
    if quantity == "displacement":
        r = e * s
    elif quantity == "velocity":
        r = e * (wd * c - sig * s)
    elif quantity == "acceleration":
        r = e * ((sig**2 - wd**2) * s - 2 * sig * wd * c)
    else:
        raise unknown_name("quantity", quantity, ("displacement", "velocity", "acceleration"), what="quantity")
    return np.where(t >= 0, r, 0.0) @ np.asarray(amps_m, float)


def instrument_record(info, *, duration: float, fs: float, quantity: str = "displacement", offset: float = 0.0,
                      snr_db: float = 35.0, time_resolution_s: float | None = None, jitter_pct: float = 0.0,
                      hum=(), pre_tap_s: float = 0.0, extra_modes=(), loop_clock: bool = False, rng=None):
    """``(stamps, y, truth)``: the record an instrument writes of the free decay described by ``info``.

    ``info`` is :func:`free_decay`'s (``frequencies_hz``, ``damping_ratio``,
    ``tip_amplitudes_m``) or any dict with those keys. What a real instrument
    adds, each optional:

    * ``quantity``: velocity or acceleration of the tip instead of its displacement;
    * ``jitter_pct``: samples taken at ``i/fs + e_i``, ``e_i`` normal with rms
      ``jitter_pct`` % of a step (clipped at 3 rms), stamped with their true times
      (a microcontroller's clock read at each sample);
    * ``time_resolution_s``: stamps printed rounded to it (1e-6: a logger's 1 us);
    * ``hum``: constant lines ``(f_hz, amplitude, phase)`` in the record's unit (mains);
    * ``pre_tap_s``: the record starts this long before the tap (quiet but for the noise);
    * ``extra_modes``: modes the model has not, ``(f_hz, zeta, tip amplitude m)`` (a torsion mode).

    White noise at ``snr_db`` below the decay's power (the quantity's).
    ``truth`` holds the frequencies (extra modes included), the hum lines,
    the tap time and the noise sigma.
    """
    rng = np.random.default_rng(rng)
    n = int(round(duration * fs))
    t_true = np.arange(n) / fs
    if jitter_pct:
        e = rng.normal(0.0, jitter_pct / 100.0 / fs, n)
        e = np.clip(e, -3 * jitter_pct / 100.0 / fs, 3 * jitter_pct / 100.0 / fs)
        if loop_clock:
            t_true = np.concatenate([[0.0], np.cumsum(1.0 / fs + e[1:])])
        else:
            t_true = t_true + e
    f = list(np.asarray(info["frequencies_hz"], float))
    z = list(np.asarray(info["damping_ratio"], float))
    a = list(np.asarray(info["tip_amplitudes_m"], float))
    for fe, ze, ae in extra_modes:
        f.append(fe)
        z.append(ze)
        a.append(ae)
    clean = tip_response(t_true - pre_tap_s, f, z, a, quantity)
    after = t_true >= pre_tap_s
    power = float(np.mean((clean[after] - clean[after].mean()) ** 2))
    sigma = math.sqrt(power / 10 ** (snr_db / 10.0))
    y = offset + clean + rng.normal(0.0, sigma, n)
    for fh, ah, ph in hum:
        y = y + ah * np.cos(2 * math.pi * fh * t_true + ph)
    stamps = t_true if time_resolution_s is None else np.round(t_true / time_resolution_s) * time_resolution_s
    truth = {"frequencies_hz": np.array(f), "damping_ratio": np.array(z), "tip_amplitudes_m": np.array(a),
             "hum_hz": [h[0] for h in hum], "tap_s": pre_tap_s, "noise_sigma": sigma, "quantity": quantity,
             "extra_hz": [m[0] for m in extra_modes]}
    return stamps, y, truth


def nonlinear_decay(f0_hz: float, zeta: float, *, shift_pct: float, amplitude_m: float = 1e-3,
                    duration: float = 25.0, fs: float = 1650.0, higher_modes=((41.0, 0.006, 1e-4), (115.0, 0.004, 3e-5)),
                    offset: float = 0.0, snr_db: float = 40.0, quantity: str = "displacement", rng=None):
    r"""``(t, y, truth)``: a free decay whose fundamental has a cubic spring, integrated, plus linear higher modes.

    The fundamental's modal equation

    .. math:: \ddot q + 2\zeta\omega_0\dot q + \omega_0^2 q + k_3 q^3 = 0,
              \qquad k_3 = \frac{8\,s\,\omega_0^2}{3 A_0^2}

    is the Duffing oscillator whose backbone is
    :math:`\omega(A) \approx \omega_0 (1 + 3 k_3 A^2 / 8\omega_0^2)`, so its
    frequency at the initial amplitude ``A_0`` is shifted by ``s =
    shift_pct/100`` (negative: softening, the frequency rises as the motion
    decays). Integrated by :func:`scipy.integrate.solve_ivp` (DOP853, rtol
    1e-10) from ``q = 0``, ``dq/dt = A_0 omega_0`` (a tap). The higher modes
    ``(f, zeta, amplitude)`` are linear, added in closed form. ``quantity``
    velocity: ``dq/dt`` from the solution; acceleration: the modal equation's
    right-hand side at the solution. ``truth`` has ``f0_hz`` (the
    small-amplitude frequency) and ``k3``.
    """
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(rng)
    w0 = 2 * math.pi * f0_hz
    k3 = 8.0 * (shift_pct / 100.0) * w0**2 / (3.0 * amplitude_m**2)
    t = np.arange(int(round(duration * fs))) / fs
    sol = solve_ivp(lambda _, u: [u[1], -2 * zeta * w0 * u[1] - w0**2 * u[0] - k3 * u[0] ** 3],
                    (0.0, t[-1]), [0.0, amplitude_m * w0], t_eval=t, method="DOP853", rtol=1e-10,
                    atol=1e-12 * amplitude_m)
    q, v = sol.y
    q = {"displacement": q, "velocity": v,
         "acceleration": -2 * zeta * w0 * v - w0**2 * q - k3 * q**3}[quantity]
    hf = [m[0] for m in higher_modes]
    clean = q + (tip_response(t, hf, [m[1] for m in higher_modes], [m[2] for m in higher_modes], quantity)
                 if higher_modes else 0.0)
    sigma = math.sqrt(float(np.mean((clean - clean.mean()) ** 2)) / 10 ** (snr_db / 10.0))
    y = offset + clean + rng.normal(0.0, sigma, t.size)
    return t, y, {"f0_hz": f0_hz, "zeta": zeta, "k3": k3, "higher_hz": hf, "noise_sigma": sigma,
                  "shift_pct": shift_pct}


# --------------------------------------------------------------------------
# files as lab and student instruments write them (issue 23)

#: the instruments :func:`instrument_file` imitates
INSTRUMENTS = ("pi_adxl357", "arduino_adxl345", "arduino_headerless_micros", "labview_strain_lvm",
               "labview_strain_lvm_named", "adc_counts", "bom_time_stamp", "phyphox")
__all__ += ["INSTRUMENTS", "instrument_file", "write_columns", "drop_samples"]

G = 9.80665      # standard gravity [m/s^2]: accelerometers print g


def write_columns(path, columns, header=None, *, delimiter: str = ",", bom: bool = False, preamble=(),
                  formats=None, quote: bool = False, suffix_lines=()):
    """A delimited text file: optional ``preamble`` lines (a serial log's banner), an optional ``header``
    (quoted when ``quote``), one row per sample of ``columns`` (arrays, each printed with its ``formats``
    entry, default ``{:.9g}``), ``suffix_lines`` after; a UTF-8 byte-order mark first when ``bom``."""
    columns = [np.asarray(c) for c in columns]
    formats = formats or ["{:.9g}"] * len(columns)
    lines = list(preamble)
    if header is not None:
        lines.append(delimiter.join(f'"{h}"' if quote else h for h in header))
    lines += [delimiter.join(f.format(v) for f, v in zip(formats, row)) for row in zip(*columns)]
    lines += list(suffix_lines)
    Path(path).write_text(("\ufeff" if bom else "") + "\n".join(lines) + "\n", encoding="utf-8")


def drop_samples(t, y, n_drop: int, rng, run: int = 1):
    """``(t, y, dropped)``: ``n_drop`` gaps of ``run`` consecutive samples taken out at random, apart (a
    loop-timed clock that misses its turn), never at the ends."""
    rng = np.random.default_rng(rng)
    n = len(t)
    slots = rng.choice(np.arange(2, (n - 2) // (run + 1)), size=n_drop, replace=False) * (run + 1)
    gone = np.concatenate([slots + k for k in range(run)])
    keep = np.ones(n, bool)
    keep[gone] = False
    return np.asarray(t)[keep], np.asarray(y)[keep], np.sort(gone)


def instrument_file(kind: str, folder, info, *, duration: float = 6.0, rng=None) -> dict:
    """Write the record ``kind`` (:data:`INSTRUMENTS`) of the free decay ``info`` (:func:`free_decay`'s) into
    ``folder``; return ``{"file", "keys" (the manifest's record keys it needs, as TOML lines), "truth_hz",
    "quantity", "notes"}``.

    * ``pi_adxl357``: a Raspberry Pi's loop-timed clock at 2 kHz (2 % step jitter) missing one sample
      in 80 (about 1000 in 20 s at 4 kHz: gaps of two steps), ``Time,X,Y,Z`` in s and g, the vibration on
      Z over gravity, X and Y small (the signal column found by its energy), ``signal_scale`` g to m/s^2;
    * ``arduino_adxl345``: a serial log (``Initializing...``, ``ADXL345 found``) then ``micros,ax,ay,az``
      at about 800 Hz, integer microseconds, g;
    * ``arduino_headerless_micros``: the same without its header: the time column read as seconds gives
      an implausible rate and is refused naming ``time_unit`` (the file needs ``time_unit = "us"``);
    * ``labview_strain_lvm``: a LabVIEW ``.lvm`` without its header block, two tab-separated columns
      (time s, strain), 1 kHz; ``labview_strain_lvm_named``: the single-header variant (``Time\\tStrain``);
    * ``adc_counts``: ``Quantisation level,Time`` (signal first) of a 12-bit ADC (offset 2048 counts, the decay
      over +-1500 of them, 0.4 counts of noise) against time in ms, 500 Hz: ``time_unit = "ms"`` and ``signal_scale`` (counts to
      m/s^2) in the manifest;
    * ``bom_time_stamp``: ``Time Stamp,Acceleration`` with a UTF-8 byte-order mark, semicolons, 1 kHz;
    * ``phyphox``: the phone app's CSV export, quoted header ``"Time (s)","Acceleration x (m/s^2)", ...,
      "Absolute acceleration (m/s^2)"``, about 400 Hz with 1 % step jitter.
    """
    rng = np.random.default_rng(rng)
    folder = Path(folder)
    f = np.asarray(info["frequencies_hz"], float)
    amps = np.asarray(info["tip_amplitudes_m"], float)
    base = {"frequencies_hz": f, "damping_ratio": np.asarray(info["damping_ratio"], float), "tip_amplitudes_m": amps}

    def decay(fs, quantity="acceleration", **kw):
        keep = f < 0.4 * fs
        sub = {k: v[keep] for k, v in base.items()}
        t, y, truth = instrument_record(sub, duration=duration, fs=fs, quantity=quantity, rng=rng, **kw)
        return t, y, list(truth["frequencies_hz"])

    def noise(n, sd):
        return rng.normal(0.0, sd, n)

    if kind == "pi_adxl357":
        t, a, truth = decay(2000.0, jitter_pct=2.0, loop_clock=True)
        n_drop = len(t) // 80
        t, a, _ = drop_samples(t, a, n_drop, rng)
        z = 1.0 + a / G
        write_columns(folder / "pi.csv", [t, noise(t.size, 2e-4), noise(t.size, 2e-4), z], ["Time", "X", "Y", "Z"],
                      formats=["{:.6f}", "{:.6f}", "{:.6f}", "{:.6f}"])
        return {"file": "pi.csv", "keys": f'quantity = "acceleration"\nsignal_scale = {G!r}\n', "truth_hz": truth,
                "quantity": "acceleration", "gaps": n_drop}
    if kind in ("arduino_adxl345", "arduino_headerless_micros"):
        t, a, truth = decay(800.0, jitter_pct=1.0, loop_clock=True)
        us = np.round(1e6 * (t + 3.217)).astype(np.int64)          # micros() since the board started
        g = a / G
        cols = [us, g + noise(t.size, 1e-4), noise(t.size, 1e-4), 1.0 + noise(t.size, 1e-4)]
        header = None if kind == "arduino_headerless_micros" else ["micros", "ax", "ay", "az"]
        cols, header = (cols[:2], None) if header is None else (cols, header)
        write_columns(folder / "arduino.csv", cols, header, preamble=["Initializing...", "ADXL345 found",
                                                                      "range +-16 g at 800 Hz"],
                      formats=["{:d}"] + ["{:.5f}"] * (len(cols) - 1), suffix_lines=["12345"])
        keys = f'quantity = "acceleration"\nsignal_scale = {G!r}\n'
        if kind == "arduino_headerless_micros":
            keys += 'time_unit = "us"\n'
        return {"file": "arduino.csv", "keys": keys, "truth_hz": truth, "quantity": "acceleration"}
    if kind in ("labview_strain_lvm", "labview_strain_lvm_named"):
        # a gauge near the root reads curvature: higher modes relatively stronger than at the tip
        sub = {**base, "tip_amplitudes_m": amps * 2e-2 * (f / f[0])}
        keep = f < 400.0
        sub = {k: v[keep] for k, v in sub.items()}
        t, eps, tr = instrument_record(sub, duration=duration, fs=1000.0, rng=rng)
        name = "strain.lvm"
        write_columns(folder / name, [t, eps], ["Time", "Strain"] if kind.endswith("named") else None,
                      delimiter="\t", formats=["{:.6f}", "{:.6E}"])
        return {"file": name, "keys": 'quantity = "strain"\n', "truth_hz": list(tr["frequencies_hz"]),
                "quantity": "strain"}
    if kind == "adc_counts":
        t, a, truth = decay(500.0)
        scale = float(np.max(np.abs(a))) / 1500.0                 # m/s^2 per count: the decay spans +-1500 counts
        counts = np.round(2048 + a / scale + noise(t.size, 0.4)).astype(int)
        write_columns(folder / "adc.csv", [counts, 1e3 * t], ["Quantisation level", "Time"],
                      formats=["{:d}", "{:.3f}"])
        return {"file": "adc.csv", "keys": f'quantity = "acceleration"\ntime_unit = "ms"\nsignal_scale = {scale!r}\n',
                "truth_hz": truth, "quantity": "acceleration"}
    if kind == "bom_time_stamp":
        t, a, truth = decay(1000.0)
        write_columns(folder / "bom.csv", [t, a], ["Time Stamp", "Acceleration"], delimiter=";", bom=True,
                      formats=["{:.6f}", "{:.6e}"])
        return {"file": "bom.csv", "keys": 'quantity = "acceleration"\n', "truth_hz": truth, "quantity": "acceleration"}
    if kind == "phyphox":
        t, a, truth = decay(400.0, jitter_pct=1.0)
        ax, ay = noise(t.size, 3e-3), 0.3 * a + noise(t.size, 3e-3)
        az = a + G + noise(t.size, 3e-3)
        mag = np.sqrt(ax**2 + ay**2 + az**2)
        write_columns(folder / "phyphox.csv", [t, ax, ay, az, mag],
                      ["Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)", "Acceleration z (m/s^2)",
                       "Absolute acceleration (m/s^2)"], quote=True, formats=["{:.9E}"] * 5)
        return {"file": "phyphox.csv", "keys": 'quantity = "acceleration"\n', "truth_hz": truth,
                "quantity": "acceleration"}
    raise unknown_name("instrument", kind, INSTRUMENTS, what="instrument")
