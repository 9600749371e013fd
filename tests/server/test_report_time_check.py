"""Issue 21 item 4: the time-domain check in the HTML report (server/reports/calibration.py): the measured decay
and the answered rig's laid over each other, the rms residual in the title; absent without a ``time_check``."""
from __future__ import annotations

import math
from unittest.mock import patch

from cablelink.server.reports import calibration as report


def _answer(with_check: bool) -> dict:
    t = [0.01 * i for i in range(200)]
    meas = [1e-3 * math.exp(-0.5 * x) * math.sin(2 * math.pi * 8.48 * x) for x in t]
    model = [0.9 * v for v in meas]
    rec = {"name": "tap", "measured_hz": [8.48], "model_hz": [8.48], "calibrated_hz": [8.48]}
    if with_check:
        rec["time_check"] = {"rig": "slack_transition", "T0_N": 0.298, "k_N_per_m": 3700.0, "time_s": t,
                             "measured_m": meas, "model_m": model, "rms_residual_m": 3.2e-5, "rms_residual_pct": 10.0}
    return {"effect": "none", "explained": False, "headline": "not explained", "records": [rec]}


def test_time_check_figure_is_drawn_with_its_residual():
    with patch.object(report, "get_plotlyjs", lambda: ""):
        page = report.calibration_html(_answer(True))
        bare = report.calibration_html(_answer(False))
    assert "time-domain check" in page and "rms residual 0.032 mm (10 % of the signal)" in page
    assert "slack_transition rig" in page
    assert "time-domain check" not in bare
    # both curves, the measured one in mm (1 mm peak scale: 1e3 x the metres)
    assert '"name":"measured"' in page and '"name":"model (slack_transition rig)"' in page
