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

``calibration_html(answer, records=None)``: ``records`` are the
:class:`solver.calibration.MeasuredRecord` of the answer (from
``calibrate_manifest(..., return_records=True)``); without them the spectra
are left out. ``render`` is the same function.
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


def _rows(r):
    """Indices of a record's components the model explains (model_hz not null)."""
    return [i for i, m in enumerate(r["model_hz"]) if m is not None]


def _frequency_figure(answer):
    recs = answer["records"]
    fig = make_subplots(rows=1, cols=2, subplot_titles=("frequency [Hz]: measured, model before, calibrated",
                                                      "error 100 (model - measured)/measured [%]"))
    labels, meas, before, after, eb, ea, se = [], [], [], [], [], [], []
    for r in recs:
        for i in _rows(r):
            f = r["measured_hz"][i]
            labels.append(f"{r['name']} m{r.get('model_mode', list(range(1, 99)))[i]}")
            meas.append(f)
            se.append(r.get("frequency_se_hz", [0] * 99)[i])
            before.append(r["model_hz"][i])
            after.append(r["calibrated_hz"][i])
            eb.append(100 * (r["model_hz"][i] - f) / f)
            ea.append(100 * (r["calibrated_hz"][i] - f) / f)
    fig.add_trace(go.Bar(x=labels, y=meas, name="measured", error_y=dict(type="data", array=se)), 1, 1)
    fig.add_trace(go.Bar(x=labels, y=before, name="model (declared)"), 1, 1)
    fig.add_trace(go.Bar(x=labels, y=after, name=f"calibrated ({answer['effect']})"), 1, 1)
    best = answer.get("best_candidate") or {}
    if best and best.get("effect") != answer["effect"]:
        bh = [r["best_candidate_hz"][i] for r in recs for i in _rows(r)]
        fig.add_trace(go.Bar(x=labels, y=bh, name=f"best candidate ({best['effect']}, not accepted)"), 1, 1)
    fig.add_trace(go.Bar(x=labels, y=eb, name="error before [%]"), 1, 2)
    fig.add_trace(go.Bar(x=labels, y=ea, name="error after [%]"), 1, 2)
    fig.update_yaxes(type="log", row=1, col=1)
    fig.update_layout(barmode="group", height=460, template="plotly_white", margin=dict(t=50, b=120))
    return fig


def _spectrum_figures(answer, records):
    figs = []
    by_name = {r.name: r for r in records or []}
    for r in answer["records"]:
        rec = by_name.get(r["name"])
        ident = getattr(rec, "identification", None) if rec is not None else None
        if ident is None or ident.spectrum_hz is None:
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
        for fm in r["model_hz"]:
            fig.add_trace(go.Scatter(x=[fm], y=[peak * 1.5], mode="markers", marker=dict(symbol="triangle-down"),
                                     name=f"model {fm:.4f} Hz", showlegend=False))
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
    for r in answer["records"]:
        ident = getattr(by_name.get(r["name"]), "identification", None)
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


def _candidates_figure(answer):
    c = [x for x in answer["candidates"] if isinstance(x.get("score"), (int, float)) and math.isfinite(x["score"])]
    best = min(range(len(c)), key=lambda i: c[i]["score"]) if c else None
    # every candidate labelled (plotly thins crowded category ticks), the lowest BIC marked in its label
    names = [x["effect"] + (" (best BIC)" if i == best else "") for i, x in enumerate(c)]
    fig = make_subplots(rows=1, cols=2, subplot_titles=("score (BIC, lower is better)", "rms error after fit [%]"))
    fig.add_trace(go.Bar(x=names, y=[max(x["score"], 1e-3) for x in c], name="BIC",
                         marker_color=["crimson" if i == best else "steelblue" for i in range(len(c))]), 1, 1)
    fig.add_trace(go.Bar(x=names, y=[x["rms_pct"] for x in c], name="rms [%]"), 1, 2)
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
    for r in answer["records"]:
        for i, f in enumerate(r["measured_hz"]):
            z = r["damping_ratio"][i]
            if r["model_hz"][i] is None:
                rows.append("<tr class='unmatched'>" + "".join(_cell(v) for v in (
                    r["name"], "-", f"{f:.5f}", "-" if z is None else f"{z:.4f}", "not explained by the model",
                    "", "", "", "")) + "</tr>")
                continue
            rows.append("<tr>" + "".join(_cell(v) for v in (
                r["name"], r.get("model_mode", [""] * 99)[i], f"{f:.5f}", "-" if z is None else f"{z:.4f}",
                f"{r['model_hz'][i]:.5f}", f"{100 * (r['model_hz'][i] - f) / f:+.3f}",
                f"{r['calibrated_hz'][i]:.5f}", f"{100 * (r['calibrated_hz'][i] - f) / f:+.4f}",
                _num((r.get("residual_sigma") or [None] * 99)[i], "{:+.3g}"))) + "</tr>")
    head = "".join(f"<th>{h}</th>" for h in ("record", "mode", "measured [Hz]", "zeta", "model [Hz]", "error [%]",
                                             "calibrated [Hz]", "error after [%]", "best candidate's residual [sigma]"))
    return f"<table id='records'><tr>{head}</tr>{''.join(rows)}</table>"


def _params_text(params, unc=None):
    unc = unc or {}
    return ", ".join(f"{k} = {_num(v, '{:.5g}')}" + (f" &plusmn; {_num(unc.get(k), '{:.2g}')}" if k in unc else "")
                     for k, v in params.items()) or "-"


def _candidates_table(answer):
    head = "".join(f"<th>{h}</th>" for h in ("effect", "parameters", "rms after [%]", "chi2", "BIC", "p", "significant",
                                             "explains the data", "note"))
    rows = []
    for c in answer["candidates"]:
        extra = ""
        if len(c.get("minima") or []) > 1:
            extra = "<br>other stations within the noise: " + "; ".join(
                _params_text(m["parameters"], m["uncertainty"]) for m in c["minima"][1:])
        rows.append("<tr>" + _cell(c["effect"]) + f"<td>{_params_text(c['parameters'], c.get('uncertainty'))}{extra}</td>"
                    + "".join(_cell(v) for v in (
                        _num(c["rms_pct"], "{:.4g}"), _num(c["chi2"], "{:.4g}"), _num(c["score"], "{:.4g}"),
                        _num(c.get("p_value"), "{:.2g}"), "yes" if c["significant"] else "no",
                        "yes" if c.get("explained") else "no", c.get("note", ""))) + "</tr>")
    return f"<table id='candidates'><tr>{head}</tr>{''.join(rows)}</table>"


def profile_figure(answer):
    """"Where along the link": chi2 over the station of every located candidate (None without one)."""
    located = [c for c in answer["candidates"] if c.get("profile")]
    if not located:
        return None
    fig = go.Figure()
    flat = flat_profiles(answer)
    for c in located:
        prof = c["profile"]
        name = c["effect"] + (" (flat within the noise: the data do not locate it)" if flat[c["effect"]] else "")
        fig.add_trace(go.Scatter(x=prof["stations_m"], y=prof["chi2"], mode="lines+markers", name=name))
        ms = [] if flat[c["effect"]] else c.get("minima") or []
        st = [next(v for k, v in m["parameters"].items() if k in ("s", "s_m", "s_k")) for m in ms]
        fig.add_trace(go.Scatter(x=st, y=[m["chi2"] for m in ms], mode="markers",
                                 marker=dict(symbol="star", size=14), name=f"{c['effect']}: minima within the noise"))
    fig.update_yaxes(type="log", title="chi2 (amplitude fitted at each station)")
    fig.update_xaxes(title="station s from the hub [m]")
    fig.update_layout(title="where along the link: chi2 profile of the located effects", height=420,
                      template="plotly_white")
    return fig


def _profile_div(answer):
    fig = profile_figure(answer)
    return "" if fig is None else fig.to_html(full_html=False, include_plotlyjs=False)


def _measure_next_table(answer):
    items = answer.get("measure_next") or []
    if not items:
        return ""
    rows = []
    for m in items:
        preds = "<br>".join(f"{html.escape(k)}: {v:.5g} Hz" for k, v in m["predictions_hz"].items())
        rows.append(f"<tr>{_cell(m['what'])}<td>{preds}</td>{_cell(_num(m['expected_se_hz'], '{:.2g}'))}"
                    f"{_cell(_num(m['separation_sigma'], '{:.3g}'))}</tr>")
    head = "".join(f"<th>{h}</th>" for h in ("measurement", "candidates' predictions", "expected se [Hz]",
                                             "separation [se]"))
    return f"<h2>What to measure next</h2><table id='measure-next'><tr>{head}</tr>{''.join(rows)}</table>"


def calibration_html(answer: dict, records=None) -> str:
    figs = [_frequency_figure(answer)] + _spectrum_figures(answer, records) + _stabilisation_figures(answer, records) \
        + [_candidates_figure(answer)]
    divs = "\n".join(f.to_html(full_html=False, include_plotlyjs=False) for f in figs)
    def num(x, spec):
        return spec.format(x) if isinstance(x, (int, float)) and x is not None else "-"
    params = ", ".join(f"{k} = {num(v, '{:.6g}')} &plusmn; {num(answer.get('uncertainty', {}).get(k), '{:.2g}')}"
                       for k, v in answer["parameters"].items()) or "-"
    eb, ea = answer["error_before"], answer["error_after"]
    physics = html.escape(answer.get("physics") or "")
    title = html.escape(str(answer.get("manifest", "calibration")))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>cablelink calibration: {title}</title>
<script type="text/javascript">{get_plotlyjs()}</script>
<style>body{{font-family:sans-serif;margin:1.5em;max-width:1300px}} table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}} .k{{font-weight:bold}}
#headline{{font-size:1.25em;font-weight:bold;padding:.4em}} .ok{{background:#e3f4e3}} .bad{{background:#fbe3e3}}</style></head>
<body><h1>cablelink calibration</h1><p>{title}</p>
<p id="headline" class="{'ok' if answer.get('explained') else 'bad'}">{html.escape(answer.get('headline', ''))}</p>
{_verdict_details(answer)}
{_measure_next_table(answer)}
<p><span class="k">effect:</span> {html.escape(answer['effect'])} &nbsp; <span class="k">parameters:</span> {params}</p>
<p><span class="k">error before:</span> rms {eb['rms_pct']:.4g} %, max {eb['max_pct']:.4g} % &nbsp;
<span class="k">after:</span> rms {ea['rms_pct']:.4g} %, max {ea['max_pct']:.4g} %</p>
<p>{physics}</p>
{_table(answer)}
<h2>Candidates</h2>
{_candidates_table(answer)}
{divs}
{_profile_div(answer)}
<script type="application/json" id="answer">{html.escape(json.dumps(json_safe(answer)))}</script>
</body></html>
"""


def _verdict_details(answer):
    gof = answer.get("goodness_of_fit") or {}
    out = [f"<p><span class='k'>goodness of fit:</span> chi2 = {_num(gof.get('chi2'), '{:.4g}')} for "
           f"{gof.get('dof', '-')} dof, p = {_num(gof.get('p_value'), '{:.3g}')}, model-error floor "
           f"{_num(gof.get('floor_pct'), '{:g}')} % (residuals over sqrt(se^2 + (floor f)^2))</p>"]
    partial = answer.get("partial_explanation")
    if partial:
        out.append(f"<p><span class='k'>significant partial explanation (not the explanation):</span> "
                   f"{html.escape(partial['effect'])} ({_params_text(partial['parameters'], partial['uncertainty'])}), "
                   f"leaves {_num(partial['rms_pct'], '{:.4g}')} % rms</p>")
    unexplained = answer.get("not_explained_by_model") or []
    if unexplained:
        out.append("<p id='unmatched'><span class='k'>not explained by the model</span> (no model mode within a "
                   f"factor {math.exp(MATCH_TOL):.3g}): " + ", ".join(f"{html.escape(u['record'])} {u['frequency_hz']:.4f} Hz"
                                               for u in unexplained) + "</p>")
    if answer.get("mirror_note"):
        out.append(f"<p><span class='k'>station ambiguous:</span> {html.escape(answer['mirror_note'])}: "
                   + "; ".join(_params_text(m["parameters"], m["uncertainty"]) for m in answer.get("minima", []))
                   + "</p>")
    return "\n".join(out)


render = calibration_html
