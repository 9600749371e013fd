"""``cablelink sweep``: frequencies over a parameter range (Fig. 12 and beyond)."""
from __future__ import annotations

import sys

import numpy as np

from cablelink.solver.frequencies import SWEEP_PARAMETERS, sweep
from cablelink.solver.parameters import ParameterError, check_number

from .common import add_json_option, add_rig_options, emit_json, rig_of, table
from .freq import check_modes

SWEEP_POINTS_MAX = 1_000_000


def add_arguments(p):
    """The options of ``cablelink sweep`` (its one-line help is in server/cli.py)."""
    add_rig_options(p)
    p.add_argument("--param", required=True, help=f"parameter to vary ({', '.join(SWEEP_PARAMETERS)})")
    p.add_argument("--start", type=float, required=True)
    p.add_argument("--stop", type=float, required=True)
    p.add_argument("--num", type=int, default=50, help=f"number of points (1-{SWEEP_POINTS_MAX})")
    p.add_argument("--modes", type=int, default=5, metavar="N")
    add_json_option(p)
    p.set_defaults(run=run)


def run(args) -> int:
    check_modes(args.modes)
    if not 1 <= args.num <= SWEEP_POINTS_MAX:
        raise ParameterError("--num", f"must be from 1 to {SWEEP_POINTS_MAX}, got {args.num}")
    for name in ("start", "stop"):
        check_number(f"--{name}", getattr(args, name))
    rig = rig_of(args)
    values = np.linspace(args.start, args.stop, args.num)
    bar = None
    if args.num * args.modes > 20_000 and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=args.num, unit="cfg", desc=f"sweep {args.param}", file=sys.stderr)

    def progress(done, total):
        if bar is not None:
            bar.update(done - bar.n)

    try:
        answer = sweep(rig, args.param, values, args.modes, progress=progress).to_json()
    finally:
        if bar is not None:
            bar.close()
    if emit_json(args, answer):
        return 0
    step = max(1, len(values) // 20)
    rows = [[f"{v:.6g}", *(f"{x:.5g}" for x in wo[:3]), *(f"{x:.5g}" for x in w[:3])]
            for v, wo, w in list(zip(answer["values"], answer["without_cables_hz"], answer["with_cables_hz"]))[::step]]
    print(table([args.param, "f1 no cab", "f2 no cab", "f3 no cab", "f1 cab", "f2 cab", "f3 cab"], rows))
    if step > 1:
        print(f"(every {step}th of {len(values)} rows; --json for all)")
    return 0
