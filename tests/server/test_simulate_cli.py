"""`cablelink simulate`: bad input in one line (exit 2), the CSV, JSON and HTML it writes.

Moved from tests/solver/test_simulation.py (they test the command line).
"""
from __future__ import annotations

import csv
import json

import pytest

from cablelink.server.cli import main
from cablelink.solver.simulation import CSV_COLUMNS


@pytest.mark.parametrize("argv", [
    ["--duration", "-1"], ["--modes", "0"], ["--profile", "bogus"], ["--set", "EI=nan"], ["--set", "k=inf"],
    ["--fs", "0"], ["--zeta", "x"], ["--scenario", "no-such-scenario"],
])
def test_cli_bad_input_exit_2_one_line(argv, capsys):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("cablelink: error:")


def test_cli_writes_csv_json_html(tmp_path, capsys):
    csv_p, js_p, html_p = tmp_path / "a.csv", tmp_path / "a.json", tmp_path / "a.html"
    rc = main(["simulate", "--scenario", "tang2021-steel", "--duration", "1.5", "--fs", "200",
               "--csv", str(csv_p), "--json", str(js_p), "--html", str(html_p)])
    assert rc == 0
    with open(csv_p) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == list(CSV_COLUMNS)
    assert len(rows) == 1 + 301
    data = json.loads(js_p.read_text())
    assert data["params"]["EI"] == 0.1775 and len(data["tip_m"]) == 301
    text = html_p.read_text()
    assert "<script src=" not in text and "Plotly" in text and "Fig. 9" in text
