"""``cablelink calibrate``: identify measured records, trace the residual to an effect, report before/after."""
from __future__ import annotations

import math
import sys

from cablelink.solver.calibration import DEFAULT_MODEL_FLOOR_PCT, EFFECT_NAMES, MATCH_TOL, calibrate, check_model_floor
from cablelink.solver.calibration import measured_records
from cablelink.solver.parameters import ParameterError
from cablelink.solver.records import load_manifest

from .common import add_json_option, emit_json, table, write_atomic


def add_arguments(p):
    """The options of ``cablelink calibrate`` (its one-line help is in server/cli.py)."""
    p.add_argument("manifest", metavar="MANIFEST", help="measurement manifest (TOML)")
    p.add_argument("--effects", default="auto", metavar="auto|NAME,...",
                   help=f"candidate effects (default auto: {', '.join(EFFECT_NAMES)})")
    p.add_argument("--allow-outside", action="store_true",
                   help="let record files lie outside the manifest's folder (trusted local files only)")
    p.add_argument("--list-se-pct", type=float, default=None, metavar="PCT",
                   help="standard error of listed frequencies_hz without frequencies_se_hz, in %% (default 0.5)")
    p.add_argument("--model-floor-pct", default=None, metavar="PCT",
                   help="relative model-error floor added to every frequency's standard error, in %% "
                        f"(default: the manifest's model_floor_pct, else {DEFAULT_MODEL_FLOOR_PCT})")
    add_json_option(p)
    p.add_argument("--html", metavar="PATH", help="write an HTML report (plotly, self-contained)")
    p.set_defaults(run=run)


def parse_effects(text: str):
    text = (text or "auto").strip()
    if text in ("auto", "none"):
        return text
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise ParameterError("--effects", "empty list of effects")
    for n in names:
        if n not in EFFECT_NAMES:
            raise ParameterError("--effects", f"unknown effect {n!r} (known: auto, {', '.join(EFFECT_NAMES)})")
    return names


def _fmt(x, spec="{:.5g}"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return spec.format(x)


def _values(d: dict, unc: dict | None = None) -> str:
    unc = unc or {}
    return ", ".join(f"{k} = {v:.6g}" + (f" +- {_fmt(unc.get(k), '{:.2g}')}" if k in unc else "") for k, v in d.items())


def format_answer(answer: dict) -> str:
    rows = []
    for r in answer["records"]:
        for i, f in enumerate(r["measured_hz"]):
            z = r["damping_ratio"][i]
            if r["model_hz"][i] is None:
                rows.append([r["name"], "-", _fmt(f, "{:.5f}"), _fmt(r["frequency_se_hz"][i], "{:.2g}"), _fmt(z, "{:.4f}"),
                             "not explained by the model", "", "", "", ""])
                continue
            rows.append([r["name"], str(r["model_mode"][i]), _fmt(f, "{:.5f}"), _fmt(r["frequency_se_hz"][i], "{:.2g}"),
                         _fmt(z, "{:.4f}"), _fmt(r["model_hz"][i], "{:.5f}"), _fmt(r["error_before_pct"][i], "{:+.3f}"),
                         _fmt(r["calibrated_hz"][i], "{:.5f}"), _fmt(r["error_after_pct"][i], "{:+.4f}"),
                         _fmt(r["residual_sigma"][i], "{:+.3g}")])
    out = [answer.get("manifest", ""), "", answer["headline"], *measure_next_lines(answer), "",
           table(["record", "mode", "measured [Hz]", "se [Hz]", "zeta", "model [Hz]", "error [%]",
                  "calibrated [Hz]", "error after [%]", "best residual [sigma]"], rows)]
    harm = [(r["name"], h) for r in answer["records"] for h in r.get("harmonics_hz", [])]
    if harm:
        out.append("")
        out.append("harmonics left out (not structural modes): " + ", ".join(f"{n} {h:.4f} Hz" for n, h in harm))
    out += identification_lines(answer)
    eb, ea = answer["error_before"], answer["error_after"]
    params = ", ".join(f"{k} = {v:.6g} +- {_fmt(answer['uncertainty'].get(k), '{:.2g}')}"
                       for k, v in answer["parameters"].items())

    unexplained = answer.get("not_explained_by_model") or []
    if unexplained:
        out.append(f"not explained by the model (no model mode within a factor {math.exp(MATCH_TOL):.3g}): "
                   + ", ".join(f"{u['record']} {u['frequency_hz']:.4f} Hz" for u in unexplained))
    gof = answer["goodness_of_fit"]
    out += ["", f"effect: {answer['effect']}" + (f"  ({params})" if params else ""),
            f"explained: {'yes' if answer['explained'] else 'no'}  (chi2 = {gof['chi2']:.4g} for {gof['dof']} dof, "
            f"p = {_fmt(gof['p_value'], '{:.3g}')}; model-error floor {gof['floor_pct']:g} %)",
            f"error before: rms {eb['rms_pct']:.4g} %, max {eb['max_pct']:.4g} %",
            f"error after:  rms {ea['rms_pct']:.4g} %, max {ea['max_pct']:.4g} %"]
    partial = answer.get("partial_explanation")
    if partial:
        out.append(f"significant partial explanation (not the explanation): {partial['effect']} "
                   f"({_values(partial['parameters'], partial['uncertainty'])}), leaves {partial['rms_pct']:.4g} % rms")
    if answer.get("physics"):
        out.append(f"why: {answer['physics']}")
    if answer.get("minima") and len(answer["minima"]) > 1:
        out += ["", f"{answer['best_candidate']['effect']}: {len(answer['minima'])} stations fit within the noise:"]
        out += [f"  {_values(m['parameters'], m['uncertainty'])}  (chi2 {m['chi2']:.4g}, rms {m['rms_pct']:.4g} %)"
                for m in answer["minima"]]
        out.append("  " + answer["mirror_note"])
    out += ["", "candidates (ranked by BIC = chi2 + p ln n, lower is better):"]
    crow = []
    for c in answer["candidates"]:
        ps = ", ".join(f"{k}={v:.5g}" for k, v in c["parameters"].items())
        if len(c.get("minima") or []) > 1:
            ps += f" (+{len(c['minima']) - 1} other station{'s' if len(c['minima']) > 2 else ''})"
        crow.append([c["effect"], ps or "-", _fmt(c["rms_pct"], "{:.4g}"), _fmt(c["chi2"], "{:.4g}"),
                     _fmt(c["score"], "{:.4g}"), "yes" if c["significant"] else "no",
                     "yes" if c["explained"] else "no", c.get("note", "")])
    out.append(table(["effect", "parameters", "rms after [%]", "chi2", "score", "significant", "explains", "note"], crow))
    return "\n".join(out)


def measure_next_lines(answer: dict) -> list[str]:
    """"What to measure next", printed right after the verdict (before the tables it would follow)."""
    nxt = answer.get("measure_next") or []
    out = []
    if nxt:
        out += ["", "what to measure next (predictions of the candidates; separation in expected standard errors):"]
        for m in nxt:
            preds = "; ".join(f"{k}: {v:.4g} Hz" for k, v in m["predictions_hz"].items())
            out.append(f"  {m['what']}: {preds}  (se {m['expected_se_hz']:.2g} Hz, "
                       f"{m['separation_sigma']:.3g} sigma apart)")
    return out


def identification_lines(answer: dict) -> list[str]:
    """What the identification did to each record: time base, window, band, lines that are not modes."""
    out = []
    for r in answer["records"]:
        ident = r.get("identification") or {}
        if not ident:
            continue
        notes = []
        tb = ident.get("time_base")
        if tb and tb.get("jitter_max_us", 0) > 0.01:
            # the step-to-step scatter is the jitter; the stamps' distance from the grid is drift (a loop-timed
            # clock wanders like a random walk), reported apart
            notes.append(f"step {1e6 * tb['step_s']:.4f} us fitted ({tb['fs_hz']:.6g} Hz), jitter (step to step) rms "
                         f"{_fmt(tb.get('step_rms_pct'), '{:.2g}')} % of the step, drift "
                         f"{_fmt(tb.get('drift_ppm'), '{:+.3g}')} ppm over the record (stamps up to "
                         f"{_fmt(tb.get('wander_max_steps'), '{:.3g}')} steps from the uniform grid)")
        reading = r.get("reading") or {}
        gaps = reading.get("gaps") or {}
        if gaps.get("count"):
            notes.append(f"{gaps['count']} gaps of missed samples filled ({gaps['missing']} samples, "
                         f"{gaps['share_pct']:.3g} % of the record, longest {gaps['longest_missing']}) by "
                         f"{gaps['method']}")
        if reading.get("time_unit_from") == "header" or reading.get("skipped_lines"):
            notes.append(f"time column {reading.get('time_column')!r} in {reading.get('time_unit')} "
                         f"({reading.get('time_unit_from')}), signal column {reading.get('signal_column')!r}"
                         + (f", {reading['skipped_lines']} lines before the data skipped"
                            if reading.get("skipped_lines") else ""))
        if reading.get("signal_choice"):
            notes.append(reading["signal_choice"])
        if ident.get("tap_s") is not None:
            notes.append(f"free decay from the tap at {ident['tap_s']:.4g} s")
        band = ident.get("band_hz")
        if band and (ident.get("band_auto") is False or ident.get("decimation", 1) > 1):
            notes.append(f"band {band[0]:.4g}-{band[1]:.4g} Hz" + (f", decimated by {ident['decimation']}"
                                                                   if ident.get("decimation", 1) > 1 else ""))
        if ident.get("quantity", "displacement") != "displacement":
            notes.append(f"{ident['quantity']} record (amplitudes as displacement)")
        inter = [m for m in ident.get("modes", []) if m.get("interference")]
        if inter:
            notes.append("interference, not modes: " + ", ".join(f"{m['frequency_hz']:.4f} Hz ({m['interference']})"
                                                                 for m in inter))
        moving = [m for m in ident.get("modes", []) if m.get("amplitude_dependent")]
        if moving:
            notes.append("frequency moves with amplitude: " + ", ".join(
                f"{m['frequency_hz']:.4f} +- {m['frequency_se_hz']:.2g} Hz" for m in moving))
        if ident.get("rejected"):
            notes.append(f"{len(ident['rejected'])} components rejected (" + "; ".join(
                f"{x['frequency_hz']:.4g} Hz: {x['reason']}" for x in ident["rejected"][:3]) +
                ("; ..." if len(ident["rejected"]) > 3 else "") + ")")
        if notes:
            out.append(f"{r['name']}: " + "; ".join(notes))
    return ([""] + out) if out else []


def run(args) -> int:
    effects = parse_effects(args.effects)
    floor = None if args.model_floor_pct is None else check_model_floor(args.model_floor_pct, "--model-floor-pct")
    kw = {} if args.list_se_pct is None else {"list_se_pct": args.list_se_pct}
    manifest = load_manifest(args.manifest, confine=not args.allow_outside, **kw)
    progress = None
    if sys.stderr.isatty():
        # long records take seconds: say where the identification is (stderr only, never in --json output)
        def progress(stage, frac):
            print(f"\r{stage[:70]:<70} {100 * frac:3.0f} %", end="", file=sys.stderr, flush=True)
    recs = measured_records(manifest, progress)
    if progress is not None:
        print("\r" + " " * 76 + "\r", end="", file=sys.stderr, flush=True)
    answer = calibrate(recs, effects, model_floor_pct=floor if floor is not None else manifest.model_floor_pct)
    answer["manifest"] = manifest.title
    # the JSON first: a report that fails must not lose the answer
    to_stdout = emit_json(args, answer)
    if args.html:
        from cablelink.server.reports.calibration import calibration_html
        write_atomic(args.html, calibration_html(answer, recs))
    if to_stdout:
        return 0
    print(format_answer(answer))
    if args.html:
        print(f"\nHTML report: {args.html}", file=sys.stderr)
    return 0
