"""The calibration's Jacobian near a factor of 1 (issue 24's kernel run found it).

The positive parameters are fitted in log space, where the declared value (a factor of 1) is x = 0. scipy's
``diff_step`` is relative to |x|, so a fit that passed within 1e-17 of x = 0 took a step of 1e-25, below the
residuals' roundoff, found a Jacobian of zeros and stopped there: ``EI_factor = 1.0 +- inf`` for
``link_stiffness+material_density`` on the paper's experiment with OpenBLAS's SkylakeX kernels, 1.009 +- 0.163
with the others. The records here are the FE model's frequencies (solver/fem.py, not the solver the fit uses)
of the link as declared, listed with a standard error of 1e-4 f.
"""
from __future__ import annotations

import numpy as np
import pytest

from cablelink.solver.calibration import measured_records
from cablelink.solver.calibration.effects import EFFECTS
from cablelink.solver.calibration.least_squares import fit_least_squares, forward_difference_jacobian
from cablelink.solver.calibration.observations import n_model_modes, observations
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import Rig
from cablelink.solver.records import load_manifest

N_ELEMENTS = 400          # the FE model's error at 400 elements: ~1e-8 of these frequencies, 1e-4 of the noise
RECORDS = ((False, 3), (True, 3))


def _manifest(folder, rho_factor: float = 1.0):
    lines = ['scenario = "tang2021-steel"']
    for cables, modes in RECORDS:
        rig = Rig(cables=cables)
        f = fe_frequencies(rig.replace(rho=rig.rho * rho_factor), modes, n_elements=N_ELEMENTS).tolist()
        lines += ["[[record]]", f'name = "{"cable" if cables else "nocable"}"', f"frequencies_hz = {f}",
                  f"frequencies_se_hz = {[x * 1e-4 for x in f]}", f"cables = {'true' if cables else 'false'}"]
    path = folder / "link.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_standard_error_at_the_declared_value(tmp_path):
    """Records of the link as declared (the FE model's frequencies): the fit of ``link_density`` ends at
    rho_factor = 1 - 1e-8, x = -1e-8, where scipy's relative step was 1e-15 and its Jacobian noise; the standard
    error must be the one of the FE model's own sensitivities (central differences of ln f in ln rho, step 1e-4,
    each residual a relative error over the listed 1e-4: ``se = 1 / sqrt(sum (1e4 d ln f / d ln rho)^2)``, chi2 per
    degree of freedom below 1). Within 1 %; scipy's step gave 5.7e-5 against 1.28e-4 (56 % low)."""
    obs = observations(measured_records(load_manifest(_manifest(tmp_path))), 0.0)
    fit = fit_least_squares(obs, EFFECTS["link_density"], n_model_modes(obs))
    assert abs(fit.x[0]) < 1e-6 and fit.chi2 < 1e-3
    h = 1e-4
    sensitivity = []
    for cables, modes in RECORDS:
        rig = Rig(cables=cables)
        up, down = (fe_frequencies(rig.replace(rho=rig.rho * np.exp(s * h)), modes, n_elements=N_ELEMENTS)
                    for s in (1, -1))
        sensitivity += list(1e4 * (np.log(up) - np.log(down)) / (2 * h))
    se_fe = 1 / np.sqrt(np.sum(np.square(sensitivity)))
    assert fit.uncertainty["rho_factor"] == pytest.approx(se_fe, rel=0.01)


def test_forward_differences_at_zero_and_at_the_upper_bound():
    """The step is 1e-7 max(1, |x|): at x = 1e-17 the derivative of a smooth function is found to 1e-6, and at
    the upper bound the step is taken inward (no evaluation outside the box)."""
    seen = []

    def fun(x):
        seen.append(x.copy())
        return np.array([np.exp(x[0]) * 36.6, np.sin(x[1]) * 29.3])
    hi = np.array([1.0, 0.5])
    remembered, jac = forward_difference_jacobian(fun, np.array([-1.0, -0.5]), hi)
    for x in (np.array([1e-17, 1e-17]), np.array([0.3, 0.5])):
        remembered(x)
        J = jac(x)
        assert J[0, 0] == pytest.approx(36.6 * np.exp(x[0]), rel=1e-6)
        assert J[1, 1] == pytest.approx(29.3 * np.cos(x[1]), rel=1e-6)
        assert J[0, 1] == 0 and J[1, 0] == 0
    assert all(np.all(x <= hi) for x in seen)


def test_a_step_per_coordinate():
    """``step`` may be one per coordinate (the slack transition's T0 takes a step of the averaging grid's scale,
    k/k0 the rule's): a forward difference of x^2 is 2 x + h, so each column shows the step it was taken with."""
    def fun(x):
        return np.array([x[0] ** 2, x[1] ** 2])
    remembered, jac = forward_difference_jacobian(fun, np.zeros(2), np.ones(2), step=(1e-3, 1e-7))
    x = np.array([0.5, 0.25])
    remembered(x)
    J = jac(x)
    assert J[0, 0] == pytest.approx(1.0 + 1e-3, abs=1e-10)
    assert J[1, 1] == pytest.approx(0.5 + 1e-7, abs=1e-8)
