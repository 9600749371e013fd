"""``cablelink simulate``: the paper's manoeuvre and free vibration (Sect. 4, Figs. 8-11)."""
from __future__ import annotations

import math

from cablelink.solver.limits import LIMITS, check_samples
from cablelink.solver.manoeuvre import PROFILES
from cablelink.solver.parameters import ParameterError, check_number
from cablelink.solver.scenario import load_scenario
from cablelink.solver.shaping import DEFAULT_EI_TOLERANCE, SHAPERS, compare, design_shaper
from cablelink.solver.simulation import DEFAULT_ZETA, scenario_settings, simulate
from cablelink.solver.simulation.options import SimulationOptions

from .common import add_json_option, add_rig_options, emit_json, print_hints, rig_of, table, write_atomic


def add_arguments(p):
    """The options of ``cablelink simulate`` (its one-line help is in server/cli.py)."""
    add_rig_options(p)
    p.add_argument("--duration", type=float, default=6.0, metavar="T", help="simulated time [s] (default 6)")
    p.add_argument("--fs", type=float, default=1000.0, metavar="HZ", help="output sample rate [Hz] (default 1000)")
    p.add_argument("--modes", type=int, default=8, metavar="N", help=f"number of modes (1-{LIMITS.model_modes}, default 8)")
    p.add_argument("--profile", choices=None, metavar="NAME", help=f"hub profile ({', '.join(PROFILES)}; default: the scenario's, else quintic)")
    p.add_argument("--angle", type=float, metavar="DEG", help="hub rotation [deg] (default: the scenario's, else 90)")
    p.add_argument("--move-time", type=float, metavar="S", help="duration of the hub motion [s] (default: the scenario's, else 1)")
    p.add_argument("--zeta", type=str, metavar="Z[,Z...]", help=f"modal damping ratio(s) (default: the scenario's, else {DEFAULT_ZETA})")
    p.add_argument("--no-axial-softening", action="store_true", help="leave out the cables' compression (the paper's model)")
    p.add_argument("--centrifugal", action="store_true", help="add the centrifugal stiffening of the rotating link")
    p.add_argument("--drive", choices=("angle", "torque"), default="angle", help="prescribed hub angle or motor torque on Jm")
    p.add_argument("--max-step", type=float, metavar="S", help="one integration step [s] throughout (default: 20 ms, finer from the start of the motion for as long as an error estimate of 0.2 %% of the peak needs)")
    add_shaper_options(p, choices=SHAPERS)
    p.add_argument("--csv", metavar="PATH", help="write the time series (CONVENTIONS.md columns)")
    p.add_argument("--html", metavar="PATH", help="write an HTML report (plotly, self-contained)")
    add_json_option(p)
    p.set_defaults(run=run)


def add_shaper_options(p, *, choices=None, metavar=None, default=None, help_kind=None):
    """--shaper, --shaper-modes, --shaper-tolerance (shared with ``cablelink shape``)."""
    p.add_argument("--shaper", choices=choices, metavar=metavar, default=default,
                   help=help_kind or "shape the hub command with an input shaper designed from the model "
                                     "(the CSV's theta_rad is then the shaped command)")
    p.add_argument("--shaper-modes", type=int, default=2, metavar="N",
                   help="modes the shaper covers, by convolution (default 2: with cables the second mode matters; "
                        "at most 4 and the model's --modes)")
    p.add_argument("--shaper-tolerance", type=float, metavar="PCT",
                   help=f"EI's vibration tolerance [%%] (default {100 * DEFAULT_EI_TOLERANCE:g})")


def shaper_tolerance(args):
    """--shaper-tolerance as a fraction (None if not given); the solver checks its range and names it."""
    if args.shaper_tolerance is None:
        return None
    _finite("shaper_tolerance", args.shaper_tolerance)
    return args.shaper_tolerance / 100.0


def _zeta(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ParameterError("zeta", f"must be numbers separated by commas, got {text!r}") from None
    if not values:
        raise ParameterError("zeta", "needs at least one value")
    return values


def _finite(name, value):
    """An optional option's value, checked finite (solver.parameters.check_number names it)."""
    return value if value is None else check_number(name, value)


def manoeuvre_and_zeta(args):
    """The manoeuvre and modal damping of ``--scenario`` with ``--profile``, ``--move-time``, ``--angle``
    and ``--zeta`` over it (shared by ``simulate`` and ``shape``)."""
    tables = load_scenario(args.scenario).tables if args.scenario else {}
    over = {"profile": args.profile, "move_time": args.move_time,
            "angle": math.radians(args.angle) if args.angle is not None else None}
    man, zeta = scenario_settings(tables, **over)
    if args.zeta is not None:
        zeta = _zeta(args.zeta)
    return man, zeta


def run(args) -> int:
    for name in ("duration", "fs", "angle", "move_time", "max_step"):
        _finite(name.replace("_", "-") if name in ("move_time", "max_step") else name, getattr(args, name))
    if not args.duration > 0:
        raise ParameterError("duration", f"must be > 0, got {args.duration:g}")
    if not args.fs > 0:
        raise ParameterError("fs", f"must be > 0, got {args.fs:g}")
    check_samples(args.duration, args.fs, LIMITS.run_samples)     # before a shaper is designed (the solver's cap)
    options = SimulationOptions(modes=args.modes, axial_softening=not args.no_axial_softening,
                                centrifugal=args.centrifugal, drive=args.drive, max_step=args.max_step)
    rig = rig_of(args)
    man, zeta = manoeuvre_and_zeta(args)
    sim = dict(options.keywords(), duration=args.duration, fs=args.fs, zeta=zeta)
    shaped = None
    if args.shaper is not None:
        shaper = design_shaper(rig, args.shaper, args.shaper_modes, zeta=zeta, tolerance=shaper_tolerance(args),
                               model_modes=args.modes)
        shaped = compare(rig, shaper, manoeuvre=man, **sim)
        res = shaped.shaped
    else:
        if args.shaper_tolerance is not None:
            shaper_tolerance(args)
        res = simulate(rig, manoeuvre=man, **sim)
    if args.csv:
        write_atomic(args.csv, res.to_csv())
    if args.html:
        from ..reports.simulation import simulation_report
        write_atomic(args.html, simulation_report(res, title=f"cablelink simulate: {args.scenario or 'Table 1 rig'}"))
    answer = res.to_json()
    print_hints(answer.get("hints", []))
    if shaped is not None:
        answer.update(shaped.to_dict())
    if emit_json(args, answer):
        return 0
    s = res.summary()
    rows = [["peak tip deflection [mm]", 1e3 * s["peak_tip_m"]],
            ["peak d_rtp [mm]", 1e3 * s["peak_d_rtp_m"]],
            ["peak tension, cable 1 [N]", s["peak_tension1_N"]],
            ["peak tension, cable 2 [N]", s["peak_tension2_N"]],
            ["free-vibration frequency [Hz]", s["free_vibration_hz"] if s["free_vibration_hz"] is not None else float("nan")],
            ["modal frequencies [Hz]", ", ".join(f"{f:.4g}" for f in s["modal_frequencies_hz"][:5])],
            ["integration steps", float(s["steps"])]]
    if shaped is not None:
        sh, ru, rs = shaped.shaper, shaped.residual_unshaped, shaped.residual_shaped
        rows += [[f"shaper: {sh.kind}, {sh.modes} mode(s), impulses", float(len(sh.times_s))],
                 ["time penalty [s]", sh.duration_s],
                 [f"residual tip peak, unshaped / shaped [mm] ({ru['window_s']:.3g} s after each end)",
                  f"{1e3 * ru['tip_peak_m']:.4g} / {1e3 * rs['tip_peak_m']:.4g}"],
                 ["residual tip envelope at the end, unshaped / shaped [mm]",
                  f"{1e3 * ru['tip_amplitude_m']:.4g} / {1e3 * rs['tip_amplitude_m']:.4g}"],
                 ["residual tension peak, unshaped / shaped [N]",
                  f"{ru['tension_peak_N']:.4g} / {rs['tension_peak_N']:.4g}"]]
    print(table(["quantity", "value"], rows))
    for what, path in (("CSV", args.csv), ("HTML", args.html), ("JSON", args.json)):
        if path and path != "-":
            print(f"{what}: {path}")
    return 0
