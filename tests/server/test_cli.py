"""`cablelink freq` and `cablelink sweep`: the CONVENTIONS.md answers and one-line errors."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from cablelink.server.cli import main

FREQ_KEYS = {"params", "without_cables_hz", "with_cables_hz", "chi", "nondimensional", "buckling_load_N"}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_freq_prints_table_2_with_chi(capsys):
    code, out, _ = run(capsys, "freq", "--scenario", "tang2021-steel")
    assert code == 0
    for printed in ("1.04465", "2.72422", "6.93532", "13.1097", "60.285", "1.60779"):
        assert printed in out


def test_freq_json_answer(capsys, tmp_path):
    code, out, _ = run(capsys, "freq", "--scenario", "tang2021-copper", "--json", "-")
    assert code == 0
    answer = json.loads(out)
    assert FREQ_KEYS <= set(answer)
    assert set(answer["nondimensional"]) == {"Mp", "Gamma_p", "K"}
    assert round(answer["with_cables_hz"][0], 4) == 2.0035
    assert answer["params"]["k_hub"] is None      # clamped: inf is not JSON
    path = tmp_path / "f.json"
    assert main(["freq", "--set", "T0=1", "--set", "k_hub=20", "--modes", "8", "--json", str(path)]) == 0
    answer = json.loads(path.read_text())
    assert len(answer["with_cables_hz"]) == 8 and answer["params"]["T0"] == 1.0


def test_sweep_json_rows(capsys):
    code, out, _ = run(capsys, "sweep", "--param", "K", "--start", "0", "--stop", "5000", "--num", "11",
                       "--modes", "3", "--json", "-")
    assert code == 0
    answer = json.loads(out)
    assert answer["param"] == "K" and len(answer["values"]) == 11
    assert all(len(r) == 3 for r in answer["with_cables_hz"])
    assert answer["with_cables_hz"][0] == pytest.approx(answer["without_cables_hz"][0], rel=1e-12)


@pytest.mark.parametrize("argv, needle", [
    (["freq", "--set", "EI=-1"], "EI: must be > 0"),
    (["freq", "--set", "L=abc"], "L: must be a number"),
    (["freq", "--set", "rho=nan"], "rho: is NaN"),
    (["freq", "--set", "Ei=1"], "Ei: unknown parameter"),
    (["freq", "--set", "EI"], "expected NAME=VALUE"),
    (["freq", "--scenario", "nope"], "scenario: unknown scenario 'nope'"),
    # the command line reads the user's own files (the API takes names only)
    (["freq", "--scenario", "/etc/passwd"], "scenario: /etc/passwd: not valid TOML"),
    (["freq", "--modes", "0"], "--modes: must be from 1 to 200"),
    (["freq", "--modes", "x"], "invalid int value"),
    (["freq", "--set", "T0=6"], "T0: 6 N is at or past buckling"),
    (["freq", "--set", "material=wood"], "material: unknown material"),
    (["sweep", "--param", "zz", "--start", "0", "--stop", "1"], "param: unknown parameter"),
    (["sweep", "--param", "k", "--start", "0", "--stop", "1", "--num", "0"], "--num: must be from 1"),
    (["sweep", "--param", "EI", "--start", "-1", "--stop", "1"], "EI: value -1"),
    (["sweep", "--param", "T0", "--start", "0", "--stop", "8", "--num", "9"], "buckles the link"),
    (["sweep", "--param", "k", "--start", "0", "--stop", "inf"], "--stop: must be finite"),
    (["bogus"], "invalid choice"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], err
    assert "Traceback" not in err


def test_installed_command_has_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "cablelink.server.cli", "freq", "--set", "EI=-1"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "cablelink: error: EI: must be > 0, got -1"
