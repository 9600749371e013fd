"""Reports never raise (issue 23, item 6): the HTML report of a calibration drawn from any answer shape, and
from answers with unmatched components (the crash of ``{None:.4f}``), clipped spans, taps and gaps."""
from __future__ import annotations

import json
import math
from unittest.mock import patch

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cablelink.server.reports import calibration as report
from cablelink.server.reports.calibration import _spans, _taps, calibration_html
from cablelink.solver.calibration import calibrate, measured_records
from cablelink.solver.parameters import Rig
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import free_decay, instrument_record, write_csv

_leaf = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True),
                  st.text(max_size=6))
_value = st.recursive(_leaf, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                   st.dictionaries(st.text(max_size=8), kids, max_size=4)),
                      max_leaves=20)
_KEYS = ["effect", "parameters", "uncertainty", "explained", "headline", "goodness_of_fit", "best_candidate",
         "partial_explanation", "error_before", "error_after", "records", "not_explained_by_model", "candidates",
         "physics", "measure_next", "minima", "mirror_note", "manifest"]
_RECORD_KEYS = ["name", "measured_hz", "model_hz", "calibrated_hz", "model_mode", "frequency_se_hz", "damping_ratio",
                "best_candidate_hz", "residual_sigma", "unmatched_hz", "harmonics_hz", "identification", "reading",
                "clipped", "taps"]
_number_list = st.lists(st.one_of(st.none(), st.floats(-1e3, 1e3), st.floats(allow_nan=True)), max_size=5)
_record = st.fixed_dictionaries({}, optional={k: st.one_of(_number_list, _value) for k in _RECORD_KEYS})
_answer = st.fixed_dictionaries({}, optional={**{k: _value for k in _KEYS},
                                              "records": st.lists(st.one_of(_record, _value), max_size=3)})


@settings(max_examples=60, deadline=None)
@given(_answer)
def test_the_html_report_never_raises_on_any_answer_shape(answer):
    with patch.object(report, "get_plotlyjs", lambda: ""):          # 3.6 MB of plotly.js per page is not the test
        page = calibration_html(answer)
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")


def _answer_with_unmatched(tmp_path):
    """A record with a spurious line 40 % off every model mode: an unmatched component."""
    info = free_decay(Rig(cables=False), duration=1.0, fs=400.0, rng=1, max_modes=3)[2]
    f = info["frequencies_hz"]
    t, y, _ = instrument_record(info, duration=8.0, fs=400.0, rng=2,
                                extra_modes=[(float(np.sqrt(f[1] * f[2])), 0.004, 2e-4)])
    write_csv(tmp_path / "r.csv", t, y)
    (tmp_path / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\nfile = "r.csv"\n'
                                     'cables = false\n')
    recs = measured_records(load_manifest(tmp_path / "m.toml"))
    return calibrate(recs, "none"), recs


def test_unmatched_components_clipped_spans_taps_and_gaps_are_drawn(tmp_path):
    answer, recs = _answer_with_unmatched(tmp_path)
    r = answer["records"][0]
    assert None in r["model_hz"] and r["unmatched_hz"]               # the shape that crashed the report
    page = calibration_html(answer, recs)
    fu = r["unmatched_hz"][0]
    assert f"unmatched {fu:.4f} Hz (no model mode)" in page           # in the spectrum's legend
    assert "<span class='k'>unmatched</span>" in page
    # what engineer "ident"'s clipping and taps may look like, and the reading's gaps
    r["identification"]["clipped"] = [{"start_s": 0.5, "end_s": 0.7}]
    r["identification"]["taps"] = [{"t_s": 0.0}, {"t_s": 4.0}]
    r["reading"]["gaps"] = {"count": 3, "missing": 3, "longest_missing": 1, "share_pct": 0.1, "method": "spline",
                            "first_s": [1.0, 2.0, 3.0]}
    page = calibration_html(answer, recs)
    assert "clipped, left out:</span> 0.5-0.7 s" in page and "2 taps</span> at 0 s, 4 s" in page
    assert "missed samples filled:</span> 3 gaps" in page
    json.loads(json.dumps(answer, default=str))


def test_span_and_tap_shapes():
    assert _spans([[0.1, 0.2], {"start_s": 1, "end_s": 2}, {"t0_s": 3, "t1_s": 4}, "x", [1]]) == \
        [(0.1, 0.2), (1.0, 2.0), (3.0, 4.0)]
    assert _spans({"spans_s": [[0, 1]]}) == [(0.0, 1.0)] and _spans(None) == [] and _spans([[0, math.nan]]) == []
    assert _taps([1.0, {"time_s": 2.0}, {"x": 3}]) == [1.0, 2.0] and _taps({"times_s": [5]}) == [5.0]
