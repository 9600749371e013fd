"""The calibration verdict's rules, checked on any answer by the solver's and the command line's verdict tests
(tests/solver/test_calibration_verdict.py, tests/server/test_calibrate_verdict_cli.py)."""
from __future__ import annotations

from scipy.stats import chi2 as chi2_dist

from cablelink.solver.calibration import ALPHA


def check_verdict_rules(a):
    """The flag and the decision share one rule; explained <=> p >= ALPHA; the headline says the verdict."""
    gof = a["goodness_of_fit"]
    assert set(gof) == {"chi2", "dof", "p_value", "floor_pct"}
    if gof["p_value"] is not None:
        assert abs(gof["p_value"] - chi2_dist.sf(gof["chi2"], gof["dof"])) < 1e-9
    assert a["headline"].startswith("explained: " if a["explained"] else "not explained: ")
    by_name = {c["effect"]: c for c in a["candidates"]}
    if a["effect"] != "none":
        assert a["explained"] and by_name[a["effect"]]["significant"]
        assert a["goodness_of_fit"]["p_value"] >= ALPHA
    # nothing eligible ranked above the chosen (or above the partial explanation) is significant
    chosen = (a.get("partial_explanation") or {}).get("effect", a["effect"])
    for c in a["candidates"][1:]:
        if c["effect"] == chosen:
            break
        if not c["note"] and "+" not in c["effect"] and "+" not in chosen:
            assert not c["significant"], (c["effect"], chosen)
