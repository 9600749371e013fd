"""The README's two examples run as written (issue 13: a newcomer's first five minutes must work)."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def _block(lang: str, after: str) -> str:
    section = README[README.index(after):]
    return re.search(rf"```{lang}\n(.*?)```", section, re.S).group(1)


def test_the_python_example_runs_and_prints_table_2():
    code = _block("python", "## From Python")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = r.stdout.splitlines()
    assert out[0] == "[ 2.72422429  6.93531604 14.37799065]"          # Table 2, steel with cables: 2.724, 6.935, 14.38
    assert out[-1].startswith("not explained:"), out[-1]


@pytest.mark.slow          # 6.4 s of CPU: every command of the README's block
def test_the_command_line_example_runs(tmp_path):
    lines = [ln.split("#")[0].strip() for ln in _block("sh", "## From the command line").splitlines()]
    lines = [ln for ln in lines if ln]
    assert len(lines) >= 8
    for line in lines:
        args = line.split()
        assert args[0] == "cablelink"
        args = [str(ROOT / a) if a.startswith("scenarios/") else a for a in args[1:]]
        if args[0] == "serve":                           # a server runs until stopped: its options are parsed
            args += ["--help"]
        r = subprocess.run([sys.executable, "-m", "cablelink.server.cli", *args], cwd=tmp_path, capture_output=True, text=True,
                           timeout=300)
        assert r.returncode == 0, (line, r.stderr)
        assert "Traceback" not in r.stderr
    for name in ("sweep.json", "run.csv", "run.html", "shaped.json", "shapers.html", "calibration.html"):
        assert (tmp_path / name).stat().st_size > 0, name
