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
                "clipped", "taps", "time_check"]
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


def test_the_json_is_written_before_the_html(tmp_path, monkeypatch):
    """A report that fails must not lose the answer: --json is on disk before --html is drawn."""
    (tmp_path / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
                                     'frequencies_hz = [1.04, 3.12, 13.1]\ncables = false\n')
    seen = {}

    def failing_report(answer, records=None):
        seen["json_on_disk"] = (tmp_path / "a.json").is_file()
        raise RuntimeError("report failed")

    monkeypatch.setattr("cablelink.server.reports.calibration.calibration_html", failing_report)
    from cablelink.server.cli import main

    try:
        main(["calibrate", str(tmp_path / "m.toml"), "--effects", "none", "--json", str(tmp_path / "a.json"),
              "--html", str(tmp_path / "a.html")])
    except RuntimeError:
        pass
    assert seen == {"json_on_disk": True}
    assert json.loads((tmp_path / "a.json").read_text())["records"][0]["name"] == "r"


def _leaves(x, path=()):
    """Every path to a leaf (a number, string, bool or null) of a parsed JSON answer, and to every dict key."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield path + (k,)
            yield from _leaves(v, path + (k,))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _leaves(v, path + (i,))
    else:
        yield path


def _perturbed(answer, path, how):
    import copy

    out = copy.deepcopy(answer)
    node = out
    for p in path[:-1]:
        node = node[p]
    if how == "drop" and isinstance(node, dict):
        del node[path[-1]]
    else:
        node[path[-1]] = None if how == "null" else math.nan
    return out


def test_text_and_html_reports_with_any_one_value_null_nan_or_dropped(tmp_path):
    """The answer of a record with an unmatched component, every value nulled, made NaN or its key dropped in
    turn: the command line's text never raises; the HTML neither (for every key of the answer and its records)."""
    from cablelink.server.commands.calibrate import format_answer

    answer, _ = _answer_with_unmatched(tmp_path)
    answer = json.loads(json.dumps(answer, default=float))
    answer["records"][0]["identification"]["stabilisation"] = []      # thousands of poles add nothing here
    paths = [p for p in dict.fromkeys(_leaves(answer)) if p]
    assert len(paths) > 200
    for path in paths:
        for how in ("null", "nan", "drop"):
            format_answer(_perturbed(answer, path, how))
    shallow = [p for p in paths if len(p) == 1 or (p[0] == "records" and len(p) == 3)]
    with patch.object(report, "get_plotlyjs", lambda: ""):
        for path in shallow:
            for how in ("null", "drop"):
                calibration_html(_perturbed(answer, path, how))
