"""``cablelink calibrate``: identify measured records, trace the residual to an effect, report before/after."""
from __future__ import annotations

import math
import sys

from cablelink.solver.calibration import DEFAULT_MODEL_FLOOR_PCT, EFFECT_NAMES, MATCH_TOL, calibrate, check_model_floor
from cablelink.solver.calibration.effects import AUTO_EFFECTS
from cablelink.solver.calibration import measured_records
from cablelink.solver.errors import check_known
from cablelink.solver.parameters import ParameterError
from cablelink.solver.records import load_manifest

from .common import add_json_option, emit_json, table, write_atomic


def add_arguments(p):
    """The options of ``cablelink calibrate`` (its one-line help is in server/cli.py)."""
    p.add_argument("manifest", metavar="MANIFEST", help="measurement manifest (TOML)")
    p.add_argument("--effects", default="auto", metavar="auto|NAME,...",
                   help=f"candidate effects (default auto: {', '.join(AUTO_EFFECTS)}; by name also: "
                        f"{', '.join(n for n in EFFECT_NAMES if n not in AUTO_EFFECTS)})")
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
    check_known(names, EFFECT_NAMES, what="effect", field_of=lambda _: "--effects")     # before any record is read
    return names


def _fmt(x, spec="{:.5g}"):
    """``x`` formatted, or "-" for what is no finite number (null, NaN, a string): a report never raises."""
    if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x):
        return "-"
    return spec.format(x)


def _d(x) -> dict:
    return x if isinstance(x, dict) else {}


def _l(x) -> list:
    """The dicts of a list (an answer's records, candidates, ...), or [] for anything else."""
    return [v for v in x if isinstance(v, dict)] if isinstance(x, list) else []


def _at(x, i):
    return x[i] if isinstance(x, list) and 0 <= i < len(x) else None


def _values(d: dict, unc: dict | None = None) -> str:
    unc = _d(unc)
    return ", ".join(f"{k} = {_fmt(v, '{:.6g}')}" + (f" +- {_fmt(unc.get(k), '{:.2g}')}" if k in unc else "")
                     for k, v in _d(d).items())


def format_answer(answer: dict) -> str:
    """The readable table of a calibration answer; it never raises on the answer's shape (absent, null or NaN
    values print "-")."""
    answer = _d(answer)
    records = _l(answer.get("records"))
    rows = []
    for r in records:
        name = str(r.get("name"))
        for i, f in enumerate(r.get("measured_hz") if isinstance(r.get("measured_hz"), list) else []):
            z, se = _at(r.get("damping_ratio"), i), _at(r.get("frequency_se_hz"), i)
            if _fmt(_at(r.get("model_hz"), i)) == "-":
                rows.append([name, "-", _fmt(f, "{:.5f}"), _fmt(se, "{:.2g}"), _fmt(z, "{:.4f}"),
                             "not explained by the model", "", "", "", ""])
                continue
            rows.append([name, str(_at(r.get("model_mode"), i)), _fmt(f, "{:.5f}"), _fmt(se, "{:.2g}"),
                         _fmt(z, "{:.4f}"), _fmt(_at(r.get("model_hz"), i), "{:.5f}"),
                         _fmt(_at(r.get("error_before_pct"), i), "{:+.3f}"),
                         _fmt(_at(r.get("calibrated_hz"), i), "{:.5f}"), _fmt(_at(r.get("error_after_pct"), i), "{:+.4f}"),
                         _fmt(_at(r.get("residual_sigma"), i), "{:+.3g}")])
    out = [str(answer.get("manifest", "")), "", str(answer.get("headline", "")), *measure_next_lines(answer), "",
           table(["record", "mode", "measured [Hz]", "se [Hz]", "zeta", "model [Hz]", "error [%]",
                  "calibrated [Hz]", "error after [%]", "best residual [sigma]"], rows)]
    harm = [(r.get("name"), h) for r in records for h in
            (r.get("harmonics_hz") if isinstance(r.get("harmonics_hz"), list) else [])]
    if harm:
        out.append("")
        out.append("harmonics left out (not structural modes): " + ", ".join(f"{n} {_fmt(h, '{:.4f}')} Hz" for n, h in harm))
    out += identification_lines(answer)
    eb, ea = _d(answer.get("error_before")), _d(answer.get("error_after"))
    unc = _d(answer.get("uncertainty"))
    params = ", ".join(f"{k} = {_fmt(v, '{:.6g}')} +- {_fmt(unc.get(k), '{:.2g}')}"
                       for k, v in _d(answer.get("parameters")).items())

    unexplained = _l(answer.get("not_explained_by_model"))
    if unexplained:
        reasons = {(r.get("name"), u.get("frequency_hz")): u.get("reason") for r in _l(answer.get("records"))
                   for u in _l(_d(_d(r).get("matching")).get("unmatched"))}
        out.append("not explained by the model (left out of every fit):")
        out += [f"  {u.get('record')} {_fmt(u.get('frequency_hz'), '{:.4f}')} Hz: "
                + str(reasons.get((u.get("record"), u.get("frequency_hz")))
                      or f"no model mode within a factor {math.exp(MATCH_TOL):.3g}") for u in unexplained]
    gof = _d(answer.get("goodness_of_fit"))
    out += ["", f"effect: {answer.get('effect')}" + (f"  ({params})" if params else ""),
            f"explained: {'yes' if answer.get('explained') is True else 'no'}  (chi2 = "
            f"{_fmt(gof.get('chi2'), '{:.4g}')} for {gof.get('dof')} dof, p = {_fmt(gof.get('p_value'), '{:.3g}')}; "
            f"model-error floor {_fmt(gof.get('floor_pct'), '{:g}')} %)",
            f"error before: rms {_fmt(eb.get('rms_pct'), '{:.4g}')} %, max {_fmt(eb.get('max_pct'), '{:.4g}')} %",
            f"error after:  rms {_fmt(ea.get('rms_pct'), '{:.4g}')} %, max {_fmt(ea.get('max_pct'), '{:.4g}')} %"]
    partial = _d(answer.get("partial_explanation"))
    if partial:
        out.append(f"significant partial explanation (not the explanation): {partial.get('effect')} "
                   f"({_values(partial.get('parameters'), partial.get('uncertainty'))}), leaves "
                   f"{_fmt(partial.get('rms_pct'), '{:.4g}')} % rms")
    if answer.get("physics"):
        out.append(f"why: {answer['physics']}")
    minima = _l(answer.get("minima"))
    if len(minima) > 1:
        out += ["", f"{_d(answer.get('best_candidate')).get('effect')}: {len(minima)} stations fit within the noise:"]
        out += [f"  {_values(m.get('parameters'), m.get('uncertainty'))}  (chi2 {_fmt(m.get('chi2'), '{:.4g}')}, "
                f"rms {_fmt(m.get('rms_pct'), '{:.4g}')} %)" for m in minima]
        out.append("  " + str(answer.get("mirror_note") or ""))
    out += ["", "candidates (ranked by BIC = chi2 + p ln n, lower is better):"]
    crow = []
    for c in _l(answer.get("candidates")):
        ps = ", ".join(f"{k}={_fmt(v, '{:.5g}')}" for k, v in _d(c.get("parameters")).items())
        cm = _l(c.get("minima"))
        if len(cm) > 1:
            ps += f" (+{len(cm) - 1} other station{'s' if len(cm) > 2 else ''})"
        crow.append([str(c.get("effect")), ps or "-", _fmt(c.get("rms_pct"), "{:.4g}"), _fmt(c.get("chi2"), "{:.4g}"),
                     _fmt(c.get("score"), "{:.4g}"), "yes" if c.get("significant") is True else "no",
                     "yes" if c.get("explained") is True else "no",
                     str(c.get("note") or ("implausible: " + str(c["implausible"]) if c.get("implausible") else ""))])
    out.append(table(["effect", "parameters", "rms after [%]", "chi2", "score", "significant", "explains", "note"], crow))
    return "\n".join(out)


def measure_next_lines(answer: dict) -> list[str]:
    """"What to measure next", printed right after the verdict (before the tables it would follow); it never
    raises on the answer's shape."""
    nxt = _l(answer.get("measure_next"))
    out = []
    if nxt:
        out += ["", "what to measure next (predictions of the candidates; separation in expected standard errors):"]
        for m in nxt:
            preds = "; ".join(f"{k}: {_fmt(v, '{:.4g}')} Hz" for k, v in _d(m.get("predictions_hz")).items())
            out.append(f"  {m.get('what')}: {preds}  (se {_fmt(m.get('expected_se_hz'), '{:.2g}')} Hz, "
                       f"{_fmt(m.get('separation_sigma'), '{:.3g}')} sigma apart)")
    if answer.get("measure_next_note"):
        out += ["", "what to measure next: " + str(answer["measure_next_note"])]
    return out


def identification_lines(answer: dict) -> list[str]:
    """What the identification did to each record: time base, window, band, lines that are not modes."""
    out = []
    for r in _l(_d(answer).get("records")):
        ident = _d(r.get("identification"))
        if not ident:
            continue
        notes = []
        tb = _d(ident.get("time_base"))
        if tb and _fmt(tb.get("jitter_max_us")) != "-" and tb["jitter_max_us"] > 0.01 and _fmt(tb.get("step_s")) != "-":
            # the step-to-step scatter is the jitter; the stamps' distance from the grid is drift (a loop-timed
            # clock wanders like a random walk), reported apart
            notes.append(f"step {1e6 * tb['step_s']:.4f} us fitted ({_fmt(tb.get('fs_hz'), '{:.6g}')} Hz), jitter "
                         "(step to step) rms "
                         f"{_fmt(tb.get('step_rms_pct'), '{:.2g}')} % of the step, drift "
                         f"{_fmt(tb.get('drift_ppm'), '{:+.3g}')} ppm over the record (stamps up to "
                         f"{_fmt(tb.get('wander_max_steps'), '{:.3g}')} steps from the uniform grid)")
        reading = _d(r.get("reading"))
        gaps = _d(reading.get("gaps"))
        if _fmt(gaps.get("count")) not in ("-", "0"):
            notes.append(f"{gaps['count']} gaps of missed samples filled ({gaps.get('missing')} samples, "
                         f"{_fmt(gaps.get('share_pct'), '{:.3g}')} % of the record, longest "
                         f"{gaps.get('longest_missing')}) by {gaps.get('method')}")
        if reading.get("time_unit_from") == "header" or reading.get("skipped_lines"):
            notes.append(f"time column {reading.get('time_column')!r} in {reading.get('time_unit')} "
                         f"({reading.get('time_unit_from')}), signal column {reading.get('signal_column')!r}"
                         + (f", {reading['skipped_lines']} lines before the data skipped"
                            if reading.get("skipped_lines") else ""))
        if reading.get("signal_choice"):
            notes.append(reading["signal_choice"])
        if _fmt(ident.get("tap_s")) != "-":
            notes.append(f"free decay from the tap at {_fmt(ident['tap_s'], '{:.4g}')} s")
        band = ident.get("band_hz") if isinstance(ident.get("band_hz"), list) else None
        decimation = ident.get("decimation") if isinstance(ident.get("decimation"), int) else 1
        if band and len(band) == 2 and (ident.get("band_auto") is False or decimation > 1):
            notes.append(f"band {_fmt(band[0], '{:.4g}')}-{_fmt(band[1], '{:.4g}')} Hz"
                         + (f", decimated by {decimation}" if decimation > 1 else ""))
        if ident.get("quantity", "displacement") not in ("displacement", None):
            notes.append(f"{ident['quantity']} record (amplitudes "
                         + ("in strain)" if ident["quantity"] == "strain" else "as displacement)"))
        modes = _l(ident.get("modes"))
        inter = [m for m in modes if m.get("interference")]
        if inter:
            notes.append("interference, not modes: " + ", ".join(
                f"{_fmt(m.get('frequency_hz'), '{:.4f}')} Hz ({m['interference']})" for m in inter))
        moving = [m for m in modes if m.get("amplitude_dependent")]
        if moving:
            notes.append("frequency moves with amplitude: " + ", ".join(
                f"{_fmt(m.get('frequency_hz'), '{:.4f}')} +- {_fmt(m.get('frequency_se_hz'), '{:.2g}')} Hz"
                for m in moving))
        rejected = _l(ident.get("rejected"))
        if rejected:
            notes.append(f"{len(rejected)} components rejected (" + "; ".join(
                f"{_fmt(x.get('frequency_hz'), '{:.4g}')} Hz: {x.get('reason')}" for x in rejected[:3]) +
                ("; ..." if len(rejected) > 3 else "") + ")")
        if notes:
            out.append(f"{r.get('name')}: " + "; ".join(str(n) for n in notes))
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
