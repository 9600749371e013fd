"""server/json_safe.py's json_text: the text the standard library writes, fast (the sweep's 9 MB)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cablelink.server.json_safe import json_safe, json_text
from cablelink.solver.frequencies import analyse, sweep
from cablelink.solver.parameters import Rig


def _stdlib(obj):
    return json.dumps(json_safe(obj), indent=2, allow_nan=False)


CASES = {
    "nested and empty": {"a": [], "b": {}, "c": [[], [1.5, 2], {}], "d": {"e": {"f": [True, False, None]}}},
    "non-finite": {"x": [1.0, math.nan, -math.inf, math.inf, 0.1], "y": math.nan, "z": [[math.inf], [2.0, -0.0]]},
    "numbers of every kind": {"ints": [1, -2, 10**30], "mixed": [1, 2.5, 3], "bools": [True, 1, 1.0],
                              "tiny": [5e-324, 1e-300, 1.7976931348623157e308, 1 / 3], "np": np.float64(0.1)},
    "strings": {"unicode": "\u00e9t\u00e9 \u2192 \"quoted\" \\ back", "list": ["a", "b\n", 1.0],
                "k\u00e9y \"q\"": 1.0},
    "numpy": {"arr": np.linspace(0.0, 1.0, 7), "mat": np.arange(6.0).reshape(2, 3), "empty": np.zeros(0),
              "ints": np.arange(3), "scalar": np.int64(4), "with nan": np.array([1.0, np.nan]), "t": (1.0, (2.0, 3))},
    "keys not strings": {"outer": {1: 2.0, 2.5: [1.0]}, "list of dicts": [{"a": 1.0}, {"b": [2.0, "s"]}]},
    "top-level list": [[1.0, 2.0], [3.0, math.nan]],
    "table with text": {"rows": [[1.0, 2.0], ["a", 3.0], [True]], "ragged": [[1.0], [2.0, 3, -math.inf]]},
    "scalar": 2.5,
}


@pytest.mark.parametrize("name", CASES)
def test_the_same_text_as_json_dumps(name):
    assert json_text(CASES[name]) == _stdlib(CASES[name])


def test_real_answers_are_written_as_json_dumps_writes_them():
    rig = Rig(k_hub=math.inf, T0=1.5)
    assert json_text(analyse(rig, 6).to_json()) == _stdlib(analyse(rig, 6).to_json())
    answer = sweep(rig, "k", np.linspace(0.0, 5e3, 300), 4).to_json()
    text = json_text(answer)
    assert text == _stdlib(answer)
    assert json.loads(text)["with_cables_hz"] == answer["with_cables_hz"]   # the same doubles back


def test_what_json_refuses_is_refused():
    with pytest.raises(TypeError):
        json_text({"a": [1.0, object()]})
