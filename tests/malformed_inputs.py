"""Malformed calibration inputs, shared by the command-line (tests/server/test_calibrate_cli.py) and the
REST API (tests/server/test_reliability.py) tables: each case builds one broken manifest or record and
names the one line of error it must give."""
from __future__ import annotations

import json

from cablelink.solver.parameters import Rig
from cablelink.solver.synthetic import free_decay, write_csv


def write_record(tmp_path, name="r.csv", duration=6.0, fs=200.0):
    t, y, _ = free_decay(Rig(cables=False), duration=duration, fs=fs, rng=1)
    write_csv(tmp_path / name, t, y)
    return t, y


def write_manifest(tmp_path, body, file='"r.csv"'):
    text = ('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
            f'file = {file}\ncables = false\n' + body)
    (tmp_path / "m.toml").write_text(text)
    return tmp_path / "m.toml"


def csv_lines(tmp_path):
    return (tmp_path / "r.csv").read_text().splitlines()


def broken_input(tmp_path, case):
    """Build the broken input of ``case``; return the manifest path and extra CLI args."""
    write_record(tmp_path)
    lines = csv_lines(tmp_path)
    extra = []
    if case == "missing file":
        m = write_manifest(tmp_path, "", file='"nope.csv"')
    elif case == "unreadable file":
        (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81garbage\x00\x9f")
        m = write_manifest(tmp_path, "", file='"bin.csv"')
    elif case == "missing column":
        (tmp_path / "r.csv").write_text("\n".join(["time_s,tip,laser_status"] + lines[1:]) + "\n")
        m = write_manifest(tmp_path, 'signal_column = "tip_m"\n')
    elif case == "non-monotonic time":
        a, b = lines[17], lines[18]
        lines[17], lines[18] = b, a
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        m = write_manifest(tmp_path, "")
    elif case == "uneven time":
        parts = lines[40].split(",")
        parts[0] = f"{float(parts[0]) + 0.002:.6f}"
        lines[40] = ",".join(parts)
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        m = write_manifest(tmp_path, "")
    elif case == "NaN line":
        parts = lines[25].split(",")
        parts[1] = "nan"
        lines[25] = ",".join(parts)
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        m = write_manifest(tmp_path, "")
    elif case == "short record":
        write_record(tmp_path, duration=1.0)
        m = write_manifest(tmp_path, "")
    elif case == "misspelt parameter":
        m = write_manifest(tmp_path, "[record.params]\nEi = 0.2\n")
    elif case == "path leaves folder":
        sub = tmp_path / "upload"
        sub.mkdir()
        m = sub / "m.toml"
        m.write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\nfile = "../r.csv"\ncables = false\n')
    elif case == "absolute path":
        m = write_manifest(tmp_path, "", file=json.dumps(str(tmp_path / "r.csv")))
    elif case == "not uff 58":
        (tmp_path / "r.uff").write_text("    -1\n   151\nmodel\n    -1\n")
        m = write_manifest(tmp_path, "", file='"r.uff"')
    elif case == "missing parameter":
        (tmp_path / "m.toml").write_text('[params]\nEI = 0.1775\n[[record]]\nname = "r"\nfile = "r.csv"\ncables = false\n')
        m = tmp_path / "m.toml"
    elif case == "unknown effect":
        m = write_manifest(tmp_path, "")
        extra = ["--effects", "hub_complience"]
    elif case == "bad toml":
        (tmp_path / "m.toml").write_text("scenario = \n[[record]\n")
        m = tmp_path / "m.toml"
    else:
        raise AssertionError(case)
    return m, extra


MALFORMED = [
    ("missing file", "nope.csv: cannot be read: no such file"),
    ("unreadable file", "bin.csv: cannot be read: not a UTF-8 text file"),
    ("missing column", "m.toml:record[1].signal_column: r.csv has no column 'tip_m'"),
    ("non-monotonic time", "r.csv:19: time_s is not increasing"),
    ("uneven time", "r.csv:41: time_s is unevenly spaced"),
    ("NaN line", "r.csv:26: tip_m is nan (NaN or infinite)"),
    ("short record", "r.csv: record is 0.995 s long, shorter than two cycles of the lowest model frequency"),
    ("misspelt parameter", "m.toml:record[1].params.Ei: unknown parameter 'Ei' (did you mean EI?"),
    ("path leaves folder", "m.toml:record[1].file: '../r.csv' leaves the manifest's folder"),
    ("absolute path", "is an absolute path; record files must lie in the manifest's folder"),
    ("not uff 58", "r.uff: has no dataset 58"),
    ("missing parameter", "m.toml:record[1].params.rho: missing: no scenario"),
    ("unknown effect", "--effects: unknown effect 'hub_complience'"),
    ("bad toml", "m.toml: is not valid TOML"),
]
