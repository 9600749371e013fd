"""A real record (tests/solver/data/usc-steel-cantilever/, CC BY-SA 4.0): the USC steel cantilever's hammer test
through ``cablelink calibrate``, against the values its source and a peer published (not computed here)."""
from __future__ import annotations

import json
from pathlib import Path

from cablelink.server.cli import main

DATA = Path(__file__).resolve().parent / "data" / "usc-steel-cantilever"
#: (source's value, peer's value) [Hz]: the source states 6.62, 41.4, 116.8; sdypy-EMA's LSCF on 0-10 s after
#: the hit gives 6.6188, 41.3777, 116.889 (README.md beside the record)
PUBLISHED = ((6.62, 6.6188), (41.4, 41.3777), (116.8, 116.889))


def test_usc_cantilever_three_modes_near_the_published_values_and_the_report(tmp_path, capsys):
    out_json, out_html = tmp_path / "a.json", tmp_path / "a.html"
    assert main(["calibrate", str(DATA / "manifest.toml"), "--effects", "none", "--json", str(out_json),
                 "--html", str(out_html)]) == 0
    answer = json.loads(out_json.read_text())
    r = answer["records"][0]
    assert r["reading"]["time_column"] == "time_s" and r["reading"]["gaps"]["count"] == 0
    ident = r["identification"]
    assert abs(ident["time_base"]["fs_hz"] / (51200 / 31) - 1) < 1e-6          # the 605/606 us steps' true rate
    modes = [m for m in ident["modes"] if m["interference"] is None]
    for source, peer in PUBLISHED:
        m = min(modes, key=lambda m: abs(m["frequency_hz"] - peer))
        se = m["frequency_se_hz"]
        assert 0 < se < 0.01 * peer
        # "close": within the two published values' own disagreement plus 3 standard errors (mode 1 also moves
        # by 0.0245 Hz with the amplitude, more than that disagreement)
        assert abs(m["frequency_hz"] - peer) <= abs(source - peer) + 3 * se, (m["frequency_hz"], peer, se)
    # a plain cantilever's modes: the record's three are matched to model modes 1-3, in order
    lowest = sorted((f, mm) for f, mm in zip(r["measured_hz"], r["model_mode"]) if mm is not None)[:3]
    assert [mm for _, mm in lowest] == [1, 2, 3]
    page = out_html.read_text()
    assert "What the records held" in page and "unmatched" in page
    assert answer["explained"] is False                      # the declared rig (no sensor mass) is 11 % off
