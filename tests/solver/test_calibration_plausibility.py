"""Issue 23, item 5: a rig without cables, what to measure next only when it separates, implausible candidates.

The truths are FE models (:func:`solver.fem.fe_frequencies`) of a plain cantilever (no cables, no payload),
not the exact solver the calibration fits with; the physical ranges are checked against the values the issue
names (steel at 354 GPa, EI x 1.77, is not physical; the paper's experiment's EI x 1.19 and T0 = 1.76 N are).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.buckling import buckling_pretension
from cablelink.solver.calibration import calibrate_manifest
from cablelink.solver.calibration.fit import Fit
from cablelink.solver.calibration.next_measurement import MIN_SEPARATION_SIGMA
from cablelink.solver.calibration.plausibility import implausible_reason
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import truth_layout

#: a plain steel cantilever, 0.6 m, no payload and no cables (the rig of a teaching lab)
PLAIN = dict(EI=0.1775, rho=0.164, L=0.6, mp=0.0, Jp=0.0)


def _plain_manifest(path, truths, cables_line="cables = false"):
    """A manifest without a scenario, [params] of PLAIN and ``cables_line``, one listed record per truth."""
    lines = ["[params]", cables_line] + [f"{k} = {v!r}" for k, v in PLAIN.items()]
    for i, f in enumerate(truths):
        f = [float(x) for x in f]
        lines += ["[[record]]", f'name = "r{i + 1}"', f"frequencies_hz = {f}",
                  f"frequencies_se_hz = {[x * 1e-4 for x in f]}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _plain_truth(**changes):
    return fe_frequencies(Rig(cables=False, **PLAIN).replace(**changes), 4, n_elements=120)


def test_cables_false_in_params_needs_no_cable_parameters(tmp_path):
    m = load_manifest(_plain_manifest(tmp_path / "m.toml", [_plain_truth()]))
    assert [r.rig.cables for r in m.records] == [False]
    # a record with cables in the same manifest still needs them (D named first)
    text = (tmp_path / "m.toml").read_text() + '[[record]]\nname = "c"\nfrequencies_hz = [2.0]\ncables = true\n'
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises(ParameterError) as info:
        load_manifest(tmp_path / "c.toml")
    assert info.value.name == "c.toml:record[2].params.D" and "D, k" in info.value.reason
    # cables must be a boolean, and it stays the record's own key inside [record.params]
    (tmp_path / "b.toml").write_text(text.replace("cables = false", 'cables = "no"', 1))
    with pytest.raises(ParameterError, match="must be true or false") as info:
        load_manifest(tmp_path / "b.toml")
    assert info.value.name == "b.toml:params.cables"
    (tmp_path / "r.toml").write_text(text.replace("cables = true", "[record.params]\ncables = true"))
    with pytest.raises(ParameterError, match="belongs to the record itself"):
        load_manifest(tmp_path / "r.toml")


def test_uniform_scale_of_a_plain_cantilever_has_no_separating_measurement(tmp_path, capsys):
    """A plain cantilever 10 % stiffer than declared: EI x 1.1 and rho / 1.1 predict every mode alike (f ~
    sqrt(EI/rho)) and the rig has neither cables nor a payload to take off, so no measurement of the list
    separates them: none is listed (the issue: "with cables on", 1e-8 standard errors apart) and the note says so."""
    m = _plain_manifest(tmp_path / "m.toml", [_plain_truth(EI=1.1 * PLAIN["EI"])])
    out = tmp_path / "a.json"
    assert main(["calibrate", str(m), "--effects", "link_stiffness,link_density,hub_compliance",
                 "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    by_name = {c["effect"]: c for c in a["candidates"]}
    assert by_name["link_stiffness"]["parameters"]["EI_factor"] == pytest.approx(1.1, rel=1e-4)
    assert by_name["link_density"]["parameters"]["rho_factor"] == pytest.approx(1 / 1.1, rel=1e-4)
    assert abs(by_name["link_stiffness"]["chi2"] - by_name["link_density"]["chi2"]) < 1e-3
    assert a["measure_next"] == []
    assert "separates the candidates by 2 expected standard errors" in a["measure_next_note"]
    text = capsys.readouterr().out
    assert "what to measure next: no measurement" in text and "cables on" not in text


def test_measure_next_never_proposes_cables_for_a_rig_without_and_separates_by_two_sigma(tmp_path):
    """A tapered plain cantilever (thickness 1.2 to 0.8 of the mean, outside the library), two records of
    modes 1-2 and 1-4: not explained; what is listed separates the candidates by 2 standard errors, and none
    puts cables on a rig that has none (nor takes off a payload it does not have)."""
    rig = Rig(cables=False, **PLAIN)
    truth = fe_frequencies(rig, 4, n_elements=120, layout=truth_layout(rig, {"taper": 0.4}))
    m = _plain_manifest(tmp_path / "m.toml", [truth[:2], truth])
    a = calibrate_manifest(m, effects=["point_mass", "hub_compliance", "link_stiffness"])
    assert not a["explained"], a["headline"]
    assert a["measure_next"], a["measure_next_note"]
    for item in a["measure_next"]:
        assert item["separation_sigma"] >= MIN_SEPARATION_SIGMA
        assert item["kind"] == "mode" and item["change"] == {}, item


def test_steel_at_354_gpa_is_implausible_and_never_the_best(tmp_path, capsys):
    """The issue's case: the frequencies say EI x 1.77 (a plain steel cantilever at 354 GPa). The link
    stiffness fits exactly and is flagged implausible; it is neither the explanation nor the best candidate
    nor the partial explanation, and the headline says it."""
    m = _plain_manifest(tmp_path / "m.toml", [_plain_truth(EI=1.77 * PLAIN["EI"])])
    out = tmp_path / "a.json"
    assert main(["calibrate", str(m), "--effects", "link_stiffness,link_density,hub_compliance",
                 "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    by_name = {c["effect"]: c for c in a["candidates"]}
    assert by_name["link_stiffness"]["parameters"]["EI_factor"] == pytest.approx(1.77, rel=1e-4)
    assert "EI_factor = 1.77 outside" in by_name["link_stiffness"]["implausible"]
    assert "rho_factor" in by_name["link_density"]["implausible"]
    flagged = {i["effect"] for i in a["implausible"]}
    assert {"link_stiffness", "link_density"} <= flagged
    assert a["effect"] not in flagged and a["best_candidate"]["effect"] not in flagged
    assert a["partial_explanation"] is None or a["partial_explanation"]["effect"] not in flagged
    assert not a["explained"] and "implausible" in a["headline"]
    assert a["plausible_ranges"]["EI_factor"][1] < 1.77
    text = capsys.readouterr().out
    assert "implausible: EI_factor = 1.77" in text


def _fit(name, phys):
    return Fit(name, tuple(phys), phys, np.zeros(len(phys)), 1.0, 5, len(phys), [], [], {})


class _Obs:
    def __init__(self, rig):
        self.rig = rig


def test_physical_ranges():
    """The ranges' edges against the values the issue and the paper name."""
    cabled = [_Obs(Rig()), _Obs(Rig(cables=False))]
    assert implausible_reason(_fit("link_stiffness", {"EI_factor": 1.77}), cabled)       # steel at 354 GPa
    assert not implausible_reason(_fit("link_stiffness", {"EI_factor": 1.194}), cabled)  # the experiment's pair
    assert not implausible_reason(_fit("link_stiffness", {"EI_factor": 0.80}), cabled)   # 6 % thinner, soft steel
    assert implausible_reason(_fit("link_density", {"rho_factor": 0.78}), cabled)
    link_mass = Rig().rho * Rig().L
    assert not implausible_reason(_fit("point_mass", {"m_s": 0.5 * link_mass, "s_m": 0.3}), cabled)
    assert "m_s" in implausible_reason(_fit("point_mass", {"m_s": 1.2 * link_mass, "s_m": 0.3}), cabled)
    t_cr = buckling_pretension(Rig().replace(T0=0.0))[0]
    assert not implausible_reason(_fit("cable_pretension", {"T0": 0.35 * t_cr}), cabled)
    assert "T0" in implausible_reason(_fit("cable_pretension", {"T0": 0.95 * t_cr}), cabled)
    # a pair is implausible when either of its parameters is
    assert "EI_factor" in implausible_reason(_fit("cable_pretension+link_stiffness",
                                                  {"T0": 1.0, "EI_factor": 2.35}), cabled)
    assert math.isfinite(t_cr)


def _real_record():
    """The USC steel cantilever's record (CC BY-SA 4.0): the repository's copy of its first 12 s
    (tests/solver/data/usc-steel-cantilever/, source, licence and conversion in its README)."""
    from pathlib import Path

    return Path(__file__).resolve().parent / "data" / "usc-steel-cantilever" / "usc_beam_0-12s.csv"


@pytest.mark.slow
def test_real_steel_cantilever_without_cables(tmp_path, capsys):
    """A published hammer test of a plain steel cantilever (759 x 50.66 x 5.14 mm; material constants and
    sensor mass not stated), declared as 207 GPa steel with no payload and ``cables = false``: the modes the
    source states (6.62, 41.4, 116.8 Hz) are matched to model modes 1-3, the declared model is about 11 %
    high on all of them, and whatever the verdict no implausible candidate is the answer or the best."""
    record = _real_record()
    import shutil

    shutil.copy(record, tmp_path / "usc.csv")
    (tmp_path / "m.toml").write_text(
        'title = "USC steel cantilever"\n[params]\ncables = false\n'
        "EI = 118.7\nrho = 2.044\nL = 0.759\nmp = 0.0\nJp = 0.0\n"
        '[[record]]\nname = "usc"\nfile = "usc.csv"\nquantity = "acceleration"\nmaterial = "steel"\n')
    out = tmp_path / "a.json"
    assert main(["calibrate", str(tmp_path / "m.toml"), "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    (rec,) = a["records"]
    for stated, mode in ((6.62, 1), (41.4, 2), (116.8, 3)):
        i = int(np.argmin(np.abs(np.array(rec["measured_hz"]) - stated)))
        assert abs(rec["measured_hz"][i] / stated - 1) < 0.01 and rec["model_mode"][i] == mode
    assert 0.85 < rec["matching"]["common_ratio"] < 0.93
    flagged = {i["effect"] for i in a["implausible"]}
    assert a["effect"] not in flagged and a["best_candidate"]["effect"] not in flagged
    assert a["partial_explanation"] is None or a["partial_explanation"]["effect"] not in flagged
    # and by the materials themselves (steel's modulus and density within +-10 % and +-3 %, the strip's
    # thickness within +-5 %): the best candidate's factors
    best = a["best_candidate"]["parameters"]
    assert 0.75 < best.get("EI_factor", 1.0) < 1.3 and 0.9 < best.get("rho_factor", 1.0) < 1.1, best
    assert all("cables" not in m["change"] for m in a["measure_next"])
    assert "cables on" not in capsys.readouterr().out
