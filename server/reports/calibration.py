"""HTML report of a calibration: plotly figures with plotly.js inlined (no CDN, works offline).

* measured vs model frequency, before and after, per record and mode (and the errors in %);
* each record's spectrum (Hann-windowed, zero-padded DFT) with its identified modes and harmonics;
* each record's stabilisation diagram (poles against model order);
* the candidates' scores (BIC) and rms errors.

Beside them (issue 11):

* the verdict (explained or not, with the goodness of fit), the candidates
  table (error after, significance), the components not explained by the
  model, "where along the link" (the chi2 profile of each located effect over
  its station, with the minima within the noise) and what to measure next.

and what each record held (issue 23): how it was read (columns, time unit,
scale, lines skipped, missed samples filled, clock drift and jitter), its
components no model mode explains, harmonics, interference, clipped spans and
taps, the latter also drawn on the record's time trace.

``calibration_html(answer, records=None)``: ``records`` are the
:class:`solver.calibration.MeasuredRecord` of the answer (from
``calibrate_manifest(..., return_records=True)``); without them the spectra
are left out. ``render`` is the same function.

The report never raises on an answer's shape: a key that is absent, null, NaN
or of another type than expected draws nothing (or "-"); the tests render
arbitrary answers (tests/server/test_report_shapes.py).
"""
from __future__ import annotations

import html
import json
import math

import numpy as np
import plotly.graph_objects as go
from plotly.offline import get_plotlyjs
from plotly.subplots import make_subplots

from cablelink.solver.calibration import MATCH_TOL
from cablelink.solver.calibration.located import flat_profiles

from ..json_safe import json_safe

__all__ = ["calibration_html", "render", "profile_figure"]


def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _list(x) -> list:
    return list(x) if isinstance(x, (list, tuple)) else []


def _dict(x) -> dict:
    return x if isinstance(x, dict) else {}


def _at(x, i):
    """``x[i]`` of a list, else None."""
    x = _list(x)
    return x[i] if 0 <= i < len(x) else None


def _records(answer) -> list:
    return [r for r in _list(_dict(answer).get("records")) if isinstance(r, dict)]


def _record_of(by_name: dict, r: dict):
    """The measured record an answer's record names, or None."""
    name = r.get("name")
    return by_name.get(name) if isinstance(name, str) else None


def _rows(r):
    """Indices of a record's components the model explains (measured and model_hz numbers)."""
    return [i for i, f in enumerate(_list(r.get("measured_hz")))
            if _is_num(f) and f != 0 and _is_num(_at(r.get("model_hz"), i))]


def _frequency_figure(answer):
    recs = _records(answer)
    fig = make_subplots(rows=1, cols=2, subplot_titles=("frequency [Hz]: measured, model before, calibrated",
                                                      "error 100 (model - measured)/measured [%]"))
    labels, meas, before, after, eb, ea, se, best_hz = [], [], [], [], [], [], [], []
    for r in recs:
        for i in _rows(r):
            f = r["measured_hz"][i]
            mode = _at(r.get("model_mode"), i)
            labels.append(f"{r.get('name', '?')} m{mode if mode is not None else i + 1}")
            meas.append(f)
            se.append(_at(r.get("frequency_se_hz"), i) if _is_num(_at(r.get("frequency_se_hz"), i)) else 0.0)
            m0, m1 = r["model_hz"][i], _at(r.get("calibrated_hz"), i)
            before.append(m0)
            after.append(m1 if _is_num(m1) else None)
            eb.append(100 * (m0 - f) / f)
            ea.append(100 * (m1 - f) / f if _is_num(m1) else None)
            bh = _at(r.get("best_candidate_hz"), i)
            best_hz.append(bh if _is_num(bh) else None)
    effect = str(answer.get("effect", "none"))
    fig.add_trace(go.Bar(x=labels, y=meas, name="measured", error_y=dict(type="data", array=se)), 1, 1)
    fig.add_trace(go.Bar(x=labels, y=before, name="model (declared)"), 1, 1)
    fig.add_trace(go.Bar(x=labels, y=after, name=f"calibrated ({effect})"), 1, 1)
    best = _dict(answer.get("best_candidate"))
    if best and best.get("effect") != effect:
        fig.add_trace(go.Bar(x=labels, y=best_hz, name=f"best candidate ({best.get('effect')}, not accepted)"), 1, 1)
    fig.add_trace(go.Bar(x=labels, y=eb, name="error before [%]"), 1, 2)
    fig.add_trace(go.Bar(x=labels, y=ea, name="error after [%]"), 1, 2)
    unmatched = [(r.get("name", "?"), f) for r in recs for i, f in enumerate(_list(r.get("measured_hz")))
                 if _is_num(f) and f > 0 and not _is_num(_at(r.get("model_hz"), i))]
    if unmatched:
        fig.add_trace(go.Bar(x=[f"{n} {f:.4g} Hz" for n, f in unmatched], y=[f for _, f in unmatched],
                             name="measured, no model mode (unmatched)", marker_color="grey"), 1, 1)
    fig.update_yaxes(type="log", row=1, col=1)
    fig.update_layout(barmode="group", height=460, template="plotly_white", margin=dict(t=50, b=120))
    return fig


def _spectrum_figures(answer, records):
    figs = []
    by_name = {r.name: r for r in records or []}
    for r in _records(answer):
        rec = _record_of(by_name, r)
        ident = getattr(rec, "identification", None) if rec is not None else None
        if ident is None or getattr(ident, "spectrum_hz", None) is None:
            continue
        f, S = ident.spectrum_hz, ident.spectrum
        top = max([m.frequency_hz for m in ident.modes] + [1.0]) * 1.3
        keep = f <= min(top, f[-1])
        # at most ~4000 points
        step = max(1, int(np.count_nonzero(keep) // 4000))
        fig = go.Figure()
        fig.add_trace(go.Scatter(x=f[keep][::step], y=S[keep][::step], mode="lines", name="spectrum (Hann, zero-padded)"))
        peak = float(np.max(S[keep])) if keep.any() else 1.0
        for m in ident.modes:
            kind = "harmonic" if m.harmonic_of is not None else "mode"
            fig.add_trace(go.Scatter(x=[m.frequency_hz, m.frequency_hz], y=[peak * 1e-6, peak * 2], mode="lines",
                                     line=dict(dash="dot" if kind == "harmonic" else "dash",
                                               color="grey" if kind == "harmonic" else "crimson"),
                                     name=f"{kind} {m.frequency_hz:.4f} Hz, zeta {m.damping_ratio:.4f}"))
        for fm in _list(r.get("model_hz")):
            if not _is_num(fm):          # an unmatched component has no model mode
                continue
            fig.add_trace(go.Scatter(x=[fm], y=[peak * 1.5], mode="markers", marker=dict(symbol="triangle-down"),
                                     name=f"model {fm:.4f} Hz", showlegend=False))
        for fu in _list(r.get("unmatched_hz")):
            if _is_num(fu):
                fig.add_trace(go.Scatter(x=[fu, fu], y=[peak * 1e-6, peak * 2], mode="lines",
                                         line=dict(dash="dashdot", color="darkorange"),
                                         name=f"unmatched {fu:.4f} Hz (no model mode)"))
        fig.update_yaxes(type="log", title="amplitude [m]")
        fig.update_xaxes(title="frequency [Hz]")
        fig.update_layout(title=f"{r['name']} ({r.get('source', '')}): spectrum and identified modes", height=380,
                          template="plotly_white")
        figs.append(fig)
    return figs


def _stabilisation_figures(answer, records):
    """Per record with samples: the matrix pencil's poles against model order (stable ones filled),
    the identified modes as vertical lines, interference dotted (``Identification.stabilisation``)."""
    figs = []
    by_name = {r.name: r for r in records or []}
    for r in _records(answer):
        ident = getattr(_record_of(by_name, r), "identification", None)
        rows = getattr(ident, "stabilisation", None)
        if not rows:
            continue
        fig = go.Figure()
        for stable, name, symbol in ((True, "stable pole", "circle"), (False, "pole", "circle-open")):
            x = [f for row in rows for f, st in zip(row["frequency_hz"], row["stable"]) if st == stable]
            y = [row["order"] for row in rows for st in row["stable"] if st == stable]
            fig.add_trace(go.Scatter(x=x, y=y, mode="markers", name=name, marker=dict(symbol=symbol, size=6)))
        for m in ident.modes:
            kind = "interference" if m.interference else "harmonic" if m.harmonic_of is not None else "mode"
            fig.add_vline(x=m.frequency_hz, line_dash="dot" if kind != "mode" else "dash",
                          line_color="grey" if kind != "mode" else "crimson")
        fmax = ident.band_hz[1] if ident.band_hz and math.isfinite(ident.band_hz[1]) else None
        if fmax:
            fig.update_xaxes(range=[0, fmax])
        fig.update_xaxes(title="frequency [Hz]")
        fig.update_yaxes(title="model order")
        fig.update_layout(title=f"{r['name']}: stabilisation diagram (matrix pencil); dashed: identified modes, "
                                "dotted: harmonics and interference", height=380, template="plotly_white")
        figs.append(fig)
    return figs


def _candidates(answer) -> list:
    return [c for c in _list(_dict(answer).get("candidates")) if isinstance(c, dict)]


def _candidates_figure(answer):
    c = [x for x in _candidates(answer) if _is_num(x.get("score"))]
    best = min(range(len(c)), key=lambda i: c[i]["score"]) if c else None
    # every candidate labelled (plotly thins crowded category ticks), the lowest BIC marked in its label
    names = [str(x.get("effect", "?")) + (" (best BIC)" if i == best else "") for i, x in enumerate(c)]
    fig = make_subplots(rows=1, cols=2, subplot_titles=("score (BIC, lower is better)", "rms error after fit [%]"))
    fig.add_trace(go.Bar(x=names, y=[max(x["score"], 1e-3) for x in c], name="BIC",
                         marker_color=["crimson" if i == best else "steelblue" for i in range(len(c))]), 1, 1)
    fig.add_trace(go.Bar(x=names, y=[x.get("rms_pct") if _is_num(x.get("rms_pct")) else None for x in c],
                         name="rms [%]"), 1, 2)
    fig.update_yaxes(type="log")
    fig.update_xaxes(tickmode="array", tickvals=names, ticktext=names, tickangle=-60, tickfont=dict(size=10))
    fig.update_layout(height=460, template="plotly_white", showlegend=False, margin=dict(b=200))
    return fig


def _cell(v):
    return f"<td>{html.escape(str(v))}</td>"


def _num(x, spec):
    return spec.format(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else "-"


def _table(answer):
    rows = []
    for r in _records(answer):
        name = r.get("name", "?")
        for i, f in enumerate(_list(r.get("measured_hz"))):
            z = _num(_at(r.get("damping_ratio"), i), "{:.4f}")
            m0, m1 = _at(r.get("model_hz"), i), _at(r.get("calibrated_hz"), i)
            if not _is_num(m0):
                rows.append("<tr class='unmatched'>" + "".join(_cell(v) for v in (
                    name, "-", _num(f, "{:.5f}"), z, "not explained by the model", "", "", "", "")) + "</tr>")
                continue
            ok = _is_num(f) and f != 0
            rows.append("<tr>" + "".join(_cell(v) for v in (
                name, _at(r.get("model_mode"), i) or "", _num(f, "{:.5f}"), z, _num(m0, "{:.5f}"),
                _num(100 * (m0 - f) / f if ok else None, "{:+.3f}"), _num(m1, "{:.5f}"),
                _num(100 * (m1 - f) / f if ok and _is_num(m1) else None, "{:+.4f}"),
                _num(_at(r.get("residual_sigma"), i), "{:+.3g}"))) + "</tr>")
    head = "".join(f"<th>{h}</th>" for h in ("record", "mode", "measured [Hz]", "zeta", "model [Hz]", "error [%]",
                                             "calibrated [Hz]", "error after [%]", "best candidate's residual [sigma]"))
    return f"<table id='records'><tr>{head}</tr>{''.join(rows)}</table>"


def _params_text(params, unc=None):
    unc = _dict(unc)
    return ", ".join(f"{html.escape(str(k))} = {_num(v, '{:.5g}')}"
                     + (f" &plusmn; {_num(unc.get(k), '{:.2g}')}" if k in unc else "")
                     for k, v in _dict(params).items()) or "-"


def _candidates_table(answer):
    head = "".join(f"<th>{h}</th>" for h in ("effect", "parameters", "rms after [%]", "chi2", "BIC", "p", "significant",
                                             "explains the data", "note"))
    rows = []
    for c in _candidates(answer):
        extra = ""
        minima = [m for m in _list(c.get("minima")) if isinstance(m, dict)]
        if len(minima) > 1:
            extra = "<br>other stations within the noise: " + "; ".join(
                _params_text(m.get("parameters"), m.get("uncertainty")) for m in minima[1:])
        rows.append("<tr>" + _cell(c.get("effect", "?"))
                    + f"<td>{_params_text(c.get('parameters'), c.get('uncertainty'))}{extra}</td>"
                    + "".join(_cell(v) for v in (
                        _num(c.get("rms_pct"), "{:.4g}"), _num(c.get("chi2"), "{:.4g}"), _num(c.get("score"), "{:.4g}"),
                        _num(c.get("p_value"), "{:.2g}"), "yes" if c.get("significant") else "no",
                        "yes" if c.get("explained") else "no", c.get("note") or "")) + "</tr>")
    return f"<table id='candidates'><tr>{head}</tr>{''.join(rows)}</table>"


def profile_figure(answer):
    """"Where along the link": chi2 over the station of every located candidate (None without one)."""
    located = [c for c in _candidates(answer) if isinstance(c.get("profile"), dict)]
    if not located:
        return None
    fig = go.Figure()
    flat = flat_profiles(answer)
    for c in located:
        prof = c["profile"]
        is_flat = flat.get(str(c.get("effect")), False)
        name = str(c.get("effect", "?")) + (" (flat within the noise: the data do not locate it)" if is_flat else "")
        fig.add_trace(go.Scatter(x=_list(prof.get("stations_m")), y=_list(prof.get("chi2")), mode="lines+markers",
                                 name=name))
        ms = [] if is_flat else [m for m in _list(c.get("minima")) if isinstance(m, dict)]
        st = [next((v for k, v in _dict(m.get("parameters")).items() if k in ("s", "s_m", "s_k")), None) for m in ms]
        fig.add_trace(go.Scatter(x=st, y=[m.get("chi2") for m in ms], mode="markers",
                                 marker=dict(symbol="star", size=14), name=f"{c.get('effect', '?')}: minima within the noise"))
    fig.update_yaxes(type="log", title="chi2 (amplitude fitted at each station)")
    fig.update_xaxes(title="station s from the hub [m]")
    fig.update_layout(title="where along the link: chi2 profile of the located effects", height=420,
                      template="plotly_white")
    return fig


def _profile_div(answer):
    fig = profile_figure(answer)
    return "" if fig is None else fig.to_html(full_html=False, include_plotlyjs=False)


def _measure_next_table(answer):
    items = [m for m in _list(answer.get("measure_next")) if isinstance(m, dict)]
    if not items:
        return ""
    rows = []
    for m in items:
        preds = "<br>".join(f"{html.escape(str(k))}: {_num(v, '{:.5g}')} Hz"
                            for k, v in _dict(m.get("predictions_hz")).items())
        rows.append(f"<tr>{_cell(m.get('what', ''))}<td>{preds}</td>{_cell(_num(m.get('expected_se_hz'), '{:.2g}'))}"
                    f"{_cell(_num(m.get('separation_sigma'), '{:.3g}'))}</tr>")
    head = "".join(f"<th>{h}</th>" for h in ("measurement", "candidates' predictions", "expected se [Hz]",
                                             "separation [se]"))
    return f"<h2>What to measure next</h2><table id='measure-next'><tr>{head}</tr>{''.join(rows)}</table>"


def calibration_html(answer: dict, records=None) -> str:
    answer = _dict(answer)
    figs = [_frequency_figure(answer)] + _spectrum_figures(answer, records) + _trace_figures(answer, records) \
        + _time_check_figures(answer) + _stabilisation_figures(answer, records) + [_candidates_figure(answer)]
    divs = "\n".join(f.to_html(full_html=False, include_plotlyjs=False) for f in figs)
    unc = _dict(answer.get("uncertainty"))
    params = ", ".join(f"{html.escape(str(k))} = {_num(v, '{:.6g}')} &plusmn; {_num(unc.get(k), '{:.2g}')}"
                       for k, v in _dict(answer.get("parameters")).items()) or "-"
    eb, ea = _dict(answer.get("error_before")), _dict(answer.get("error_after"))
    physics = html.escape(str(answer.get("physics") or ""))
    title = html.escape(str(answer.get("manifest", "calibration")))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>cablelink calibration: {title}</title>
<script type="text/javascript">{get_plotlyjs()}</script>
<style>body{{font-family:sans-serif;margin:1.5em;max-width:1300px}} table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}} .k{{font-weight:bold}}
#headline{{font-size:1.25em;font-weight:bold;padding:.4em}} .ok{{background:#e3f4e3}} .bad{{background:#fbe3e3}}</style></head>
<body><h1>cablelink calibration</h1><p>{title}</p>
<p id="headline" class="{'ok' if answer.get('explained') is True else 'bad'}">{html.escape(str(answer.get('headline', '')))}</p>
{_verdict_details(answer)}
{_measure_next_table(answer)}
<p><span class="k">effect:</span> {html.escape(str(answer.get('effect', 'none')))} &nbsp; <span class="k">parameters:</span> {params}</p>
<p><span class="k">error before:</span> rms {_num(eb.get('rms_pct'), '{:.4g}')} %, max {_num(eb.get('max_pct'), '{:.4g}')} % &nbsp;
<span class="k">after:</span> rms {_num(ea.get('rms_pct'), '{:.4g}')} %, max {_num(ea.get('max_pct'), '{:.4g}')} %</p>
<p>{physics}</p>
{_table(answer)}
{_record_notes(answer)}
<h2>Candidates</h2>
{_candidates_table(answer)}
{divs}
{_profile_div(answer)}
<script type="application/json" id="answer">{html.escape(json.dumps(json_safe(answer)))}</script>
</body></html>
"""


def _verdict_details(answer):
    gof = _dict(answer.get("goodness_of_fit"))
    out = [f"<p><span class='k'>goodness of fit:</span> chi2 = {_num(gof.get('chi2'), '{:.4g}')} for "
           f"{gof.get('dof', '-')} dof, p = {_num(gof.get('p_value'), '{:.3g}')}, model-error floor "
           f"{_num(gof.get('floor_pct'), '{:g}')} % (residuals over sqrt(se^2 + (floor f)^2))</p>"]
    partial = _dict(answer.get("partial_explanation"))
    if partial:
        out.append(f"<p><span class='k'>significant partial explanation (not the explanation):</span> "
                   f"{html.escape(str(partial.get('effect', '?')))} "
                   f"({_params_text(partial.get('parameters'), partial.get('uncertainty'))}), "
                   f"leaves {_num(partial.get('rms_pct'), '{:.4g}')} % rms</p>")
    unexplained = [u for u in _list(answer.get("not_explained_by_model")) if isinstance(u, dict)]
    if unexplained:
        out.append("<p id='unmatched'><span class='k'>not explained by the model</span> (no model mode within a "
                   f"factor {math.exp(MATCH_TOL):.3g}): " + ", ".join(
                       f"{html.escape(str(u.get('record', '?')))} {_num(u.get('frequency_hz'), '{:.4f}')} Hz"
                       for u in unexplained) + "</p>")
    if answer.get("mirror_note"):
        out.append(f"<p><span class='k'>station ambiguous:</span> {html.escape(str(answer['mirror_note']))}: "
                   + "; ".join(_params_text(m.get("parameters"), m.get("uncertainty"))
                               for m in _list(answer.get("minima")) if isinstance(m, dict)) + "</p>")
    return "\n".join(out)


render = calibration_html


# --------------------------------------------------------------------------
# what each record held (issue 23): reading, gaps, clock, unmatched, harmonics, clipping, taps

_SPAN_KEYS = (("start_s", "end_s"), ("t0_s", "t1_s"), ("from_s", "to_s"), ("start", "end"))
_TAP_KEYS = ("t_s", "time_s", "start_s", "tap_s", "t0_s")


def _spans(x) -> list:
    """``[(t0, t1), ...]`` [s] from whatever shape an answer gives clipped spans in (pairs, dicts, a dict of them)."""
    if isinstance(x, dict):
        inner = next((x[k] for k in ("spans_s", "spans", "clipped_s") if k in x), None)
        if inner is not None:
            return _spans(inner)
        x = [x]
    out = []
    for item in _list(x):
        if isinstance(item, (list, tuple)) and len(item) == 2 and all(_is_num(v) for v in item):
            out.append((float(item[0]), float(item[1])))
        elif isinstance(item, dict):
            for a, b in _SPAN_KEYS:
                if _is_num(item.get(a)) and _is_num(item.get(b)):
                    out.append((float(item[a]), float(item[b])))
                    break
    return out


def _taps(x) -> list:
    """Tap times [s] from a list of numbers or dicts, or a dict holding such a list."""
    if isinstance(x, dict):
        inner = next((x[k] for k in ("times_s", "starts_s", "taps", "decays") if k in x), None)
        return _taps(inner) if inner is not None else []
    out = []
    for item in _list(x):
        if _is_num(item):
            out.append(float(item))
        elif isinstance(item, dict):
            v = next((item[k] for k in _TAP_KEYS if _is_num(item.get(k))), None)
            if v is not None:
                out.append(float(v))
    return out


def _first(d: dict, *keys):
    return next((d[k] for k in keys if d.get(k) is not None), None)


def _clipped_of(r: dict) -> list:
    ident = _dict(r.get("identification"))
    return _spans(_first(ident, "clipped", "clipping", "clipped_spans") or _first(r, "clipped", "clipping"))


def _taps_of(r: dict) -> list:
    ident = _dict(r.get("identification"))
    return _taps(_first(ident, "taps", "decays") or _first(r, "taps"))


def _esc(x) -> str:
    return html.escape(str(x))


def _reading_lines(reading: dict) -> list:
    out = []
    if not reading:
        return out
    where = [f"{_esc(reading['format'])}" if reading.get("format") else None,
             f"{_esc(reading['delimiter'])}-separated" if reading.get("delimiter") else None,
             f"header on line {_esc(reading['header_line'])}" if reading.get("header_line") else
             ("no header" if "header_line" in reading else None),
             f"data from line {_esc(reading['data_line'])}" if reading.get("data_line") else None]
    skipped = reading.get("skipped_lines")
    if _is_num(skipped) and skipped > 0:
        first = reading.get("skipped_first")
        where.append(f"{int(skipped)} line{'s' if skipped > 1 else ''} before the data skipped"
                     + (f" (the first: {_esc(first)!s})" if first else ""))
    if reading.get("decimal_comma"):
        where.append("decimal comma")
    where = [w for w in where if w]
    if where:
        out.append("read: " + ", ".join(where))
    cols = []
    if reading.get("time_column") is not None:
        cols.append(f"time column '{_esc(reading['time_column'])}' in {_esc(reading.get('time_unit', 's'))}"
                    + (f" ({_esc(reading['time_unit_from'])})" if reading.get("time_unit_from") else ""))
    if reading.get("signal_column") is not None:
        scale = reading.get("signal_scale")
        cols.append(f"signal column '{_esc(reading['signal_column'])}'"
                    + (f" times {_num(scale, '{:.6g}')}" if _is_num(scale) and scale != 1 else ""))
    if cols:
        out.append("; ".join(cols))
    if reading.get("signal_choice"):
        out.append(_esc(reading["signal_choice"]))
    gaps = _dict(reading.get("gaps"))
    if _is_num(gaps.get("count")) and gaps["count"] > 0:
        out.append(f"<span class='k'>missed samples filled:</span> {int(gaps['count'])} gaps, "
                   f"{_num(gaps.get('missing'), '{:.0f}')} samples ({_num(gaps.get('share_pct'), '{:.3g}')} % of the "
                   f"record), the longest {_num(gaps.get('longest_missing'), '{:.0f}')} samples; "
                   f"{_esc(gaps.get('method') or 'interpolated')} (frequency and damping unbiased)")
    clock = _dict(reading.get("clock"))
    if clock:
        out.append(f"clock: {_num(clock.get('fs_hz'), '{:.6g}')} Hz fitted; jitter (step to step) rms "
                   f"{_num(clock.get('jitter_step_rms_pct'), '{:.2g}')} % of the step; drift "
                   f"{_num(clock.get('drift_ppm'), '{:+.3g}')} ppm over the record, stamps up to "
                   f"{_num(clock.get('wander_max_steps'), '{:.3g}')} steps from the uniform grid")
    return out


def _record_notes(answer) -> str:
    """Per record, what it held beside its modes (nothing drawn for a record with nothing to say)."""
    items = []
    for r in _records(answer):
        lines = _reading_lines(_dict(r.get("reading")))
        ident = _dict(r.get("identification"))
        q = ident.get("quantity")
        if q and q != "displacement":
            lines.append(f"{_esc(q)} record" + (" (amplitudes in strain)" if q == "strain" else
                                                " (amplitudes as displacement)"))
        unmatched = [f for f in _list(r.get("unmatched_hz")) if _is_num(f)]
        if unmatched:
            lines.append("<span class='k'>unmatched</span> (no model mode explains them): "
                         + ", ".join(f"{f:.4f} Hz" for f in unmatched))
        harm = [f for f in _list(r.get("harmonics_hz")) if _is_num(f)]
        if harm:
            lines.append("harmonics left out: " + ", ".join(f"{f:.4f} Hz" for f in harm))
        inter = [f for f in _list(ident.get("interference_hz")) if _is_num(f)]
        if inter:
            lines.append("interference, not modes: " + ", ".join(f"{f:.4f} Hz" for f in inter))
        clipped = _clipped_of(r)
        if clipped:
            lines.append("<span class='k'>clipped, left out:</span> " + ", ".join(f"{a:.4g}-{b:.4g} s"
                                                                               for a, b in clipped))
        taps = _taps_of(r)
        if taps:
            lines.append(f"<span class='k'>{len(taps)} taps</span> at " + ", ".join(f"{t:.4g} s" for t in taps))
        if _is_num(ident.get("tap_s")):
            lines.append(f"free decay from {ident['tap_s']:.4g} s")
        rejected = [x for x in _list(ident.get("rejected")) if isinstance(x, dict)]
        if rejected:
            lines.append(f"{len(rejected)} components rejected: " + "; ".join(
                f"{_num(x.get('frequency_hz'), '{:.4g}')} Hz ({_esc(x.get('reason', ''))})" for x in rejected[:6])
                + ("; ..." if len(rejected) > 6 else ""))
        if lines:
            items.append(f"<li><span class='k'>{_esc(r.get('name', '?'))}</span><ul>"
                         + "".join(f"<li>{ln}</li>" for ln in lines) + "</ul></li>")
    return f"<h2>What the records held</h2><ul id='record-notes'>{''.join(items)}</ul>" if items else ""


def _trace_figures(answer, records):
    """Per record with samples: the signal against time (at most ~4000 points), the clipped spans shaded, the
    taps and the filled gaps marked, the analysed window's start dotted."""
    figs = []
    by_name = {getattr(r, "name", None): r for r in records or []}
    for r in _records(answer):
        rec = _record_of(by_name, r)
        t, y = getattr(rec, "time_s", None), getattr(rec, "tip_m", None)
        if t is None or y is None or len(t) != len(y) or len(t) < 2:
            continue
        clipped, taps = _clipped_of(r), _taps_of(r)
        gaps = _dict(_dict(r.get("reading")).get("gaps"))
        gap_t = [g for g in _list(gaps.get("first_s")) if _is_num(g)]
        step = max(1, len(t) // 4000)
        fig = go.Figure()
        fig.add_trace(go.Scatter(x=np.asarray(t)[::step], y=np.asarray(y)[::step], mode="lines", name="signal"))
        for a, b in clipped:
            fig.add_vrect(x0=a, x1=b, fillcolor="crimson", opacity=0.2, line_width=0)
        for tt in taps:
            fig.add_vline(x=tt, line_dash="dash", line_color="green")
        if gap_t:
            fig.add_trace(go.Scatter(x=gap_t, y=[float(np.median(y))] * len(gap_t), mode="markers",
                                     marker=dict(symbol="x", color="black"), name="missed samples filled (first)"))
        tap = _dict(r.get("identification")).get("tap_s")
        if _is_num(tap):
            fig.add_vline(x=tap, line_dash="dot", line_color="grey")
        fig.update_xaxes(title="time [s]")
        fig.update_layout(title=f"{r.get('name', '?')}: the record; shaded: clipped, left out; dashed: taps; dotted: "
                                "start of the analysed decay", height=320, template="plotly_white")
        figs.append(fig)
    return figs


def _time_check_figures(answer):
    """Per record with a ``time_check`` (issue 21): the measured free decay and the answered rig's FE free decay
    at the same initial amplitude laid over each other, the rms residual in the title."""
    figs = []
    for r in _records(answer):
        tc = _dict(r.get("time_check"))
        t, meas, model = _list(tc.get("time_s")), _list(tc.get("measured_m")), _list(tc.get("model_m"))
        if not t or len(t) != len(meas) or len(t) != len(model) or not all(_is_num(v) for v in t + meas + model):
            continue
        fig = go.Figure()
        fig.add_trace(go.Scatter(x=t, y=[1e3 * v for v in meas], mode="lines", name="measured"))
        fig.add_trace(go.Scatter(x=t, y=[1e3 * v for v in model], mode="lines", name=f"model ({tc.get('rig', '?')} rig)",
                                 line=dict(dash="dot")))
        fig.update_xaxes(title="time [s]")
        fig.update_yaxes(title="tip [mm]")
        fig.update_layout(title=f"{r.get('name', '?')}: time-domain check, the {tc.get('rig', '?')} rig's FE free decay "
                                f"(T0 = {_num(tc.get('T0_N'), '{:.4g}')} N, k = {_num(tc.get('k_N_per_m'), '{:.4g}')} "
                                f"N/m) over the measured; rms residual {_num(_at_mm(tc.get('rms_residual_m')), '{:.3g}')} "
                                f"mm ({_num(tc.get('rms_residual_pct'), '{:.3g}')} % of the signal)",
                          height=360, template="plotly_white")
        figs.append(fig)
    return figs


def _at_mm(x):
    return 1e3 * x if _is_num(x) else x
