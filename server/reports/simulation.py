"""HTML report of a time simulation: tip response (Figs. 8/10), tensions (Fig. 11), spectrum (Fig. 9).

Self-contained: plotly.js is inlined (no CDN), so the file opens offline.
"""
from __future__ import annotations

import html

import numpy as np


def _spectrum(t, y):
    """One-sided amplitude spectrum of y (Hann window, zero-padded x8)."""
    y = np.asarray(y, float) - np.mean(y)
    n = y.size
    if n < 8:
        return np.zeros(0), np.zeros(0)
    w = np.hanning(n)
    nfft = 1 << int(np.ceil(np.log2(8 * n)))
    Y = np.fft.rfft(y * w, nfft)
    dt = (t[-1] - t[0]) / (n - 1)
    f = np.fft.rfftfreq(nfft, dt)
    return f, 2 * np.abs(Y) / np.sum(w)


def simulation_report(res, *, title: str = "cablelink simulate") -> str:
    """An HTML page with three plotly figures and the run's summary."""
    import plotly.graph_objects as go
    from plotly.offline import get_plotlyjs

    t = res.time_s
    end = res.options.get("manoeuvre", {}).get("end", 0.0)
    figs = []
    f1 = go.Figure()
    f1.add_trace(go.Scatter(x=t, y=1e3 * res.d_rtp_m, name="d_rtp (payload)", line=dict(width=1.5)))
    f1.add_trace(go.Scatter(x=t, y=1e3 * res.tip_m, name="v(L, t) tip, rotating frame", line=dict(width=1, dash="dot")))
    f1.add_vline(x=end, line=dict(color="grey", dash="dash"))
    f1.update_layout(title="Tip response (Figs. 8, 10)", xaxis_title="time [s]", yaxis_title="deflection [mm]",
                     template="plotly_white", height=380)
    figs.append(f1)
    f2 = go.Figure()
    f2.add_trace(go.Scatter(x=t, y=res.tension1_N, name="cable 1 (anchor +D)", line=dict(dash="dash")))
    f2.add_trace(go.Scatter(x=t, y=res.tension2_N, name="cable 2 (anchor -D)"))
    f2.add_trace(go.Scatter(x=t, y=res.axial_load_N, name="compression P", line=dict(width=1, color="grey"), visible="legendonly"))
    f2.add_vline(x=end, line=dict(color="grey", dash="dash"))
    f2.update_layout(title="Cable tensions (Fig. 11)", xaxis_title="time [s]", yaxis_title="tension [N]",
                     template="plotly_white", height=380)
    figs.append(f2)
    free = t >= end
    f, A = _spectrum(t[free], res.d_rtp_m[free])
    f3 = go.Figure()
    if f.size:
        keep = f <= 30
        f3.add_trace(go.Scatter(x=f[keep], y=1e3 * A[keep], name="FFT of d_rtp, free vibration"))
    for i, fm in enumerate(res.modal_frequencies_hz):
        if fm <= 30:
            f3.add_vline(x=fm, line=dict(color="crimson", dash="dot"),
                         annotation_text=f"{fm:.4g} Hz", annotation_position="top right" if i % 2 == 0 else "top left")
    f3.update_layout(title="Spectrum of the free vibration, solver's frequencies marked (Fig. 9)",
                     xaxis_title="frequency [Hz]", yaxis_title="amplitude [mm]", template="plotly_white", height=380)
    figs.append(f3)
    s = res.summary()
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>"
                   for k, v in s.items())
    params = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td></tr>" for k, v in res.rig.to_dict().items())
    body = "".join(fg.to_html(full_html=False, include_plotlyjs=False) for fg in figs)
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<script type="text/javascript">{get_plotlyjs()}</script>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}} td{{padding:2px 10px}}</style></head>
<body><h1>{html.escape(title)}</h1>
{body}
<h2>Summary</h2><table>{rows}</table>
<h2>Parameters</h2><table>{params}</table>
<p>Options: {html.escape(str(res.options))}</p>
</body></html>
"""
