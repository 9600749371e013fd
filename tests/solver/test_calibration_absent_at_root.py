"""A located effect at the hub that does nothing there: its amplitude named at the lower bound, not left to roundoff.

A point mass (without rotary inertia) or a spring to ground acts on the link's deflection, which the hub holds at
zero: at s = 0 no frequency depends on its amplitude. A bounded fit that walks its station to the hub then stops
with the amplitude wherever the roundoff of its last steps left it. In the paper's experiment the four
``point_mass`` candidates ended at s = 0 with m at the lower bound 9.84e-6 kg under one root refinement and at the
upper 0.1968 kg under another (one root of 42 904 moved by 30 ulps), chi2 equal to 13 digits, and the plausibility
check then called four of them implausible: a judgement of an accident. The fit now names the one model all those
values are, the kind absent (:func:`solver.calibration.fit.absent_at_root`).

The kinds' flag (``LibraryEntry.absent_at_root``) is checked against the FE model (solver/fem.py), not against the
solver the fit uses; the records are the FE model's frequencies of the link as declared.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.calibration import measured_records
from cablelink.solver.calibration.batch import refine_batch
from cablelink.solver.calibration.effects import EFFECTS
from cablelink.solver.calibration.fit import model_frequencies, residual
from cablelink.solver.calibration.observations import n_model_modes, observations
from cablelink.solver.calibration.plausibility import implausible_reason
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import Rig
from cablelink.solver.records import load_manifest
from cablelink.solver.stations import STATION_KINDS

N_ELEMENTS = 120        # the FE model's roundoff on these frequencies ~1e-13; a station's effect is compared to it
LIBRARY_KINDS = [k for k in STATION_KINDS.values() if k.LIBRARY is not None]


def _mid_amplitude(kind, rig):
    """The geometric middle of the kind's library range on ``rig`` (a hinge: ~20 EI/L; a mass: 0.014 rho L)."""
    entry = kind.LIBRARY
    return math.sqrt(entry.lo([rig]) * entry.hi([rig]))


@pytest.mark.parametrize("kind", LIBRARY_KINDS, ids=lambda k: k.kind)
def test_the_kinds_absent_at_the_hub_change_no_frequency_there_in_the_fe_model(kind):
    """At s = 0 no FE frequency depends on the amplitude of a kind flagged ``absent_at_root`` (the middle of its
    library range against a hundredth of it: within 1e-12, the eigensolver's roundoff on one mesh), yet at
    0.3 L they do (more than 1e-4: the test sees the station); the kind not flagged (a hinge: at the hub it is in
    series with the hub's compliance) changes them at s = 0 too."""
    rig = Rig(cables=True)
    mid = _mid_amplitude(kind, rig)

    def change(s):
        f = [fe_frequencies(rig.replace(stations=(kind(s=s, **{kind.LIBRARY.field: a}),)), 4, n_elements=N_ELEMENTS)
             for a in (mid, 0.01 * mid)]
        return float(np.max(np.abs(f[0] / f[1] - 1)))
    assert change(0.3 * rig.L) > 1e-4
    if kind.LIBRARY.absent_at_root:
        assert change(0.0) < 1e-12
    else:
        assert change(0.0) > 1e-4


def _manifest(folder):
    lines = ['scenario = "tang2021-steel"']
    for cables in (False, True):
        f = fe_frequencies(Rig(cables=cables), 3, n_elements=400).tolist()
        lines += ["[[record]]", f'name = "{"cable" if cables else "nocable"}"', f"frequencies_hz = {f}",
                  f"frequencies_se_hz = {[x * 1e-4 for x in f]}", f"cables = {'true' if cables else 'false'}"]
    path = folder / "link.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("name", [k.LIBRARY.name for k in LIBRARY_KINDS if k.LIBRARY.absent_at_root])
def test_a_fit_ending_at_the_hub_reports_the_kind_absent(tmp_path, name):
    """The batch Levenberg-Marquardt with the station held at the hub, started from the middle of the amplitude's
    range: there the amplitude's Jacobian column is zero and the fit would stay where it started (red without
    :func:`absent_at_root`: m = 0.014 rho L); it must report the lower bound, the note of a bound, no implausibility,
    and the declared model's chi2 (computed here without the effect)."""
    obs = observations(measured_records(load_manifest(_manifest(tmp_path))), 0.0)
    effect = EFFECTS[name]
    lo, hi = effect.bounds(obs)
    start = 0.5 * (lo[0] + hi[0])
    [fit] = refine_batch(obs, effect, n_model_modes(obs), np.array([[start, 0.0]]),
                         np.array([[lo[0], 0.0]]), np.array([[hi[0], 0.0]]))
    amplitude = effect.params[0]
    assert fit.ok and fit.phys[effect.station] == 0.0
    assert fit.phys[amplitude] == pytest.approx(math.exp(lo[0]), rel=1e-12)
    assert fit.note == "at a bound of its range"
    assert implausible_reason(fit, obs) == ""
    declared = residual(obs, model_frequencies(obs, None, None, n_model_modes(obs)), fit.matches)
    assert fit.chi2 == pytest.approx(float(declared @ declared), rel=1e-9)


def test_a_hinge_at_the_hub_keeps_its_fitted_stiffness(tmp_path):
    """The hinge is not absent at the hub (it is the hub's compliance there): held at s = 0, its stiffness is
    fitted, not set to a bound. The records are of a clamped link, so the fit stiffens it: toward the upper
    bound, from the middle, and the rule leaves it wherever the fit ends."""
    obs = observations(measured_records(load_manifest(_manifest(tmp_path))), 0.0)
    effect = EFFECTS["hinge"]
    lo, hi = effect.bounds(obs)
    start = 0.5 * (lo[0] + hi[0])
    [fit] = refine_batch(obs, effect, n_model_modes(obs), np.array([[start, 0.0]]),
                         np.array([[lo[0], 0.0]]), np.array([[hi[0], 0.0]]))
    assert fit.x[0] > start
