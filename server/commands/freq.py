"""``cablelink freq``: Table 2/4 of any rig, with chi and the buckling load."""
from __future__ import annotations

from cablelink.solver.frequencies import analyse
from cablelink.solver.limits import LIMITS

from .common import add_json_option, add_rig_options, emit_json, print_hints, rig_of, table


def add_arguments(p):
    """The options of ``cablelink freq`` (its one-line help is in server/cli.py)."""
    add_rig_options(p)
    p.add_argument("--modes", type=int, default=5, metavar="N", help=f"number of modes (1-{LIMITS.frequency_modes}, default 5)")
    add_json_option(p)
    p.set_defaults(run=run)


def check_modes(modes):
    LIMITS.check_modes("--modes", modes, LIMITS.frequency_modes)


def run(args) -> int:
    check_modes(args.modes)
    rig = rig_of(args)
    answer = analyse(rig, args.modes).to_json()
    print_hints(answer.get("hints", []))
    if emit_json(args, answer):
        return 0
    rows = [[f"{i + 1}", wo, w, c] for i, (wo, w, c) in
            enumerate(zip(answer["without_cables_hz"], answer["with_cables_hz"], answer["chi"]))]
    print(table(["mode", "without cables [Hz]", "with cables [Hz]", "chi"], rows))
    nd = answer["nondimensional"]
    print(f"\nMp = {nd['Mp']:.6g}   Gamma_p = {nd['Gamma_p']:.6g}   K = {nd['K']:.6g}")
    print(f"Eq. 36 empirical fundamental (no cables): {answer['empirical_fundamental_hz']:.6g} Hz")
    print(f"buckling: pretension T0 = {answer['buckling_T0_N']:.6g} N (axial load {answer['buckling_load_N']:.6g} N)")
    return 0
