"""The data logger's records that tests/solver/test_records.py and tests/server/test_records_cli.py share: the
steel link without cables as the FE model gives its first four modes at the tip, recorded at the issue's rate."""
from __future__ import annotations

from cablelink.solver.parameters import Rig
from cablelink.solver.synthetic import free_decay, instrument_record

FS = 1651.6                       # the data logger's rate of the issue (steps of 605 and 606 us)
ZETAS = [0.01, 0.008, 0.006, 0.005]


def modal_truth():
    """Modal truth of the steel link without cables: the FE model's first four modes at the tip."""
    return free_decay(Rig(cables=False), duration=1.0, fs=FS, zeta=ZETAS, rng=1, max_modes=4)[2]


def record(info, **kw):
    kw = {"duration": 12.0, "fs": FS, "offset": 0.05, "rng": 3, **kw}
    return instrument_record(info, **kw)
