"""The one table of parameter rules (solver/parameter_table.py): the docs' table is generated from it, and the rig
validates what it says; the limits' table likewise (solver/limits.py).

docs/conventions.md's "Parameters" table is :func:`markdown_table` between its markers, its "Limits" table
:func:`solver.limits.markdown_table`; after an intended change, one command rewrites both there::

    .venv/bin/python tests/solver/test_parameter_table.py --write
"""
from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import pytest

from cablelink.solver import limits
from cablelink.solver.parameter_table import DOCS_BEGIN, DOCS_END, PARAMETERS, markdown_table
from cablelink.solver.parameters import PARAMETER_NAMES, ParameterError, Rig

ROOT = Path(__file__).resolve().parents[2]
CONVENTIONS = ROOT / "docs" / "conventions.md"


def _docs_block(text: str, begin: str = DOCS_BEGIN, end: str = DOCS_END) -> str:
    start, stop = text.index(begin), text.index(end) + len(end)
    return text[start:stop]


def test_conventions_table_is_the_generated_one():
    text = CONVENTIONS.read_text()
    assert text.count(DOCS_BEGIN) == 1 and text.count(DOCS_END) == 1
    assert _docs_block(text) == markdown_table(), \
        "docs/conventions.md's parameter table is not the table's: run tests/solver/test_parameter_table.py --write"


def test_conventions_limits_table_is_the_generated_one():
    text = CONVENTIONS.read_text()
    assert text.count(limits.DOCS_BEGIN) == 1 and text.count(limits.DOCS_END) == 1
    assert _docs_block(text, limits.DOCS_BEGIN, limits.DOCS_END) == limits.markdown_table(), \
        "docs/conventions.md's limits table is not solver/limits.py's: run tests/solver/test_parameter_table.py --write"


def test_every_rig_parameter_is_in_the_docs_table_once():
    block = _docs_block(CONVENTIONS.read_text())
    for name in PARAMETER_NAMES:
        assert block.count(f"| `{name}` |") == 1, name


def test_defaults_are_table_1():
    """The table's defaults against the shipped scenario of the paper's Table 1 (written from the paper, not from
    the table), and the effects absent by default."""
    scenario = tomllib.loads((ROOT / "scenarios" / "tang2021-steel.toml").read_text())["rig"]
    rules = {r.name: r for r in PARAMETERS}
    for name, value in scenario.items():
        assert rules[name].default == pytest.approx(value, rel=1e-12), name
    absent = {"k_hub": math.inf, "T0": 0.0, "e": 0.0, "m_s": 0.0, "J_s": 0.0, "k_s": math.inf}
    for name, value in absent.items():
        assert rules[name].default == value, name
    assert tuple(r.name for r in PARAMETERS) == PARAMETER_NAMES


@pytest.mark.parametrize("rule", [r for r in PARAMETERS if r.is_number], ids=lambda r: r.name)
def test_rig_enforces_the_tables_domain(rule):
    """Each rule as the docs state it: the bound refused or accepted as it is open or closed, below it refused,
    inf accepted only where the table gives it a meaning, NaN never."""
    rig = Rig()

    def refused(value) -> bool:
        try:
            rig.replace(**{rule.name: value})
        except ParameterError as err:
            assert err.name == rule.name
            return True
        return False

    assert refused(math.nan)
    assert refused(-math.inf)
    assert refused(math.inf) is (rule.infinite is None)
    if rule.lower is not None:
        assert refused(rule.lower) is rule.lower_open
        assert refused(rule.lower - 1e-3)
        assert not refused(rule.lower + 1e-3)
    if rule.within_link:
        assert not refused(0.0) and not refused(rig.L)
        assert refused(-1e-3) and refused(rig.L * (1 + 1e-9))
    if rule.lower is None and not rule.within_link:
        assert not refused(-1e-3) and not refused(1e-3)


def test_switch_refuses_a_number():
    with pytest.raises(ParameterError, match="cables: must be true or false"):
        Rig(cables=1)


def _write() -> None:
    text = CONVENTIONS.read_text()
    text = text.replace(_docs_block(text), markdown_table())
    text = text.replace(_docs_block(text, limits.DOCS_BEGIN, limits.DOCS_END), limits.markdown_table())
    CONVENTIONS.write_text(text)
    print(f"wrote the parameter and limits tables into {CONVENTIONS}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        _write()
    else:
        sys.exit("usage: test_parameter_table.py --write   (regenerates docs/conventions.md's parameter and limits tables)")
