"""``cablelink shape``: input shapers designed from the model, their residual and robustness (issue 12)."""
from __future__ import annotations


import numpy as np

from cablelink.solver.errors import check_known
from cablelink.solver.limits import LIMITS, check_samples
from cablelink.solver.manoeuvre import PROFILES
from cablelink.solver.parameters import ParameterError
from cablelink.solver.shaping import SHAPERS, sensitivity_rows, study
from cablelink.solver.simulation import DEFAULT_ZETA
from cablelink.solver.simulation.result import csv_text

from .common import add_json_option, add_rig_options, emit_json, rig_of, table, write_atomic
from .simulate import _finite, add_shaper_options, manoeuvre_and_zeta, shaper_tolerance

MAX_DELTA_NUM = 1001


def add_arguments(p):
    """The options of ``cablelink shape`` (its one-line help is in server/cli.py)."""
    add_rig_options(p)
    add_shaper_options(p, metavar="LIST", default=",".join(SHAPERS),
                       help_kind=f"shapers, separated by commas ({', '.join(SHAPERS)}; default all)")
    p.add_argument("--modes", type=int, default=8, metavar="N",
                   help=f"modes of the simulation model (1-{LIMITS.model_modes}, default 8)")
    p.add_argument("--profile", metavar="NAME", help=f"hub profile ({', '.join(PROFILES)}; default: the scenario's, else quintic)")
    p.add_argument("--angle", type=float, metavar="DEG", help="hub rotation [deg] (default: the scenario's, else 90)")
    p.add_argument("--move-time", type=float, metavar="S", help="duration of the profile [s] (default: the scenario's, else 1)")
    p.add_argument("--zeta", type=str, metavar="Z[,Z...]", help=f"modal damping ratio(s) (default: the scenario's, else {DEFAULT_ZETA})")
    p.add_argument("--no-axial-softening", action="store_true", help="leave out the cables' compression (the paper's model)")
    p.add_argument("--duration", type=float, default=6.0, metavar="T",
                   help="simulated time of the shaped and unshaped runs [s] (default 6)")
    p.add_argument("--fs", type=float, default=200.0, metavar="HZ", help="output rate of the runs' series [Hz] (default 200)")
    p.add_argument("--max-step", type=float, metavar="S", help="one integration step [s] throughout (default: the simulator's choice)")
    p.add_argument("--delta-max", type=float, default=30.0, metavar="PCT",
                   help="robustness sweep: design frequencies scaled by 1 + delta, |delta| up to PCT (default 30)")
    p.add_argument("--delta-num", type=int, default=61, metavar="N", help="values of delta (default 61)")
    p.add_argument("--shortest", type=float, metavar="MM",
                   help="also find the shortest move (unshaped and with each shaper) leaving at most MM of tip vibration")
    p.add_argument("--csv", metavar="PATH", help="write the robustness sweep (delta_pct and each shaper's residual)")
    p.add_argument("--html", metavar="PATH", help="write an HTML report (plotly, self-contained)")
    add_json_option(p)
    p.set_defaults(run=run)


def _kinds(text: str) -> list:
    kinds = [k.strip().lower() for k in text.split(",") if k.strip()]
    if not kinds:
        raise ParameterError("shaper", "give at least one shaper")
    check_known(kinds, SHAPERS, what="shaper", field_of=lambda _: "shaper")
    return list(dict.fromkeys(kinds))


def run(args) -> int:
    for name in ("duration", "fs", "angle", "move_time", "max_step", "delta_max", "shortest"):
        _finite(name, getattr(args, name))
    if not args.duration > 0:
        raise ParameterError("duration", f"must be > 0, got {args.duration:g}")
    if not args.fs > 0:
        raise ParameterError("fs", f"must be > 0, got {args.fs:g}")
    check_samples(args.duration, args.fs, LIMITS.sweep_run_samples)     # each of the sweep's many runs
    LIMITS.check_modes("modes", args.modes, LIMITS.model_modes)
    if not 0 <= args.delta_max < 100:
        raise ParameterError("delta_max", f"must be from 0 to below 100 %, got {args.delta_max:g}")
    if not 1 <= args.delta_num <= MAX_DELTA_NUM:
        raise ParameterError("delta_num", f"must be from 1 to {MAX_DELTA_NUM}, got {args.delta_num}")
    if args.shortest is not None and not args.shortest > 0:
        raise ParameterError("shortest", f"must be > 0 mm, got {args.shortest:g}")
    kinds = _kinds(args.shaper)
    tol = shaper_tolerance(args)
    rig = rig_of(args)
    man, zeta = manoeuvre_and_zeta(args)
    deltas = np.linspace(-args.delta_max, args.delta_max, args.delta_num) / 100.0 if args.delta_num > 1 else np.zeros(1)
    answer = study(rig, kinds, args.shaper_modes, tolerance=tol, manoeuvre=man, zeta=zeta, sim_modes=args.modes,
                   axial_softening=not args.no_axial_softening, duration=args.duration, fs=args.fs, deltas=deltas,
                   shortest_tolerance_m=None if args.shortest is None else args.shortest / 1e3,
                   max_step=args.max_step)
    if args.csv:
        header, rows = sensitivity_rows(answer)
        write_atomic(args.csv, csv_text(header, rows))
    if args.html:
        from ..reports.shaping import shaping_report
        write_atomic(args.html, shaping_report(answer, title=f"cablelink shape: {args.scenario or 'Table 1 rig'}"))
    if emit_json(args, answer):
        return 0
    print("design frequencies [Hz]: " + ", ".join(f"{f:.5g}" for f in answer["design_frequencies_hz"])
          + "   zeta: " + ", ".join(f"{z:.3g}" for z in answer["options"]["zeta"][:args.shaper_modes]))
    rows = []
    sens = answer["sensitivity"]
    d = np.asarray(sens["delta_pct"])
    for e in answer["shapers"]:
        sh, r = e["shaper"], e["residual"]
        band = d[np.asarray(sens["residual_pct"][sh["kind"]]) <= 5.0]
        rows.append([sh["kind"], f"{len(sh['times_s'])}", f"{e['time_penalty_s']:.4g}",
                     f"{1e3 * r['unshaped']['tip_peak_m']:.4g}", f"{1e3 * r['shaped']['tip_peak_m']:.4g}",
                     f"{100 * r['ratio']['tip_peak']:.3g}" if r["ratio"]["tip_peak"] is not None else "-",
                     f"{band.min():+.3g}..{band.max():+.3g}" if band.size else "none"]
                    + ([f"{e['shortest_move']['total_time_s']:.4g}" if e["shortest_move"]["total_time_s"] else "-"]
                       if args.shortest is not None else []))
    head = ["shaper", "impulses", "penalty [s]", "unshaped peak [mm]", "shaped peak [mm]", "ratio [%]",
            "delta with <= 5 % [%]"] + (["shortest move [s]"] if args.shortest is not None else [])
    print(table(head, rows))
    if args.shortest is not None:
        u = answer["shortest_move_unshaped"]
        print(f"shortest unshaped move leaving at most {args.shortest:g} mm: "
              + (f"{u['move_time_s']:.4g} s" if u["move_time_s"] else u.get("note", "none")))
    for what, path in (("CSV", args.csv), ("HTML", args.html), ("JSON", args.json)):
        if path and path != "-":
            print(f"{what}: {path}")
    return 0
