"""The explorer's parts own their state (issue 22 item 4 in the explorer): no part reads or sets a sibling's
attribute (its viser handles, its state); each asks through the sibling's methods.

Read from the source (ast): every ``ex.<part>.<name>`` (``self.ex.<part>``, ``self.<part>`` in the explorer,
and a local name bound to a part, ``clock = ex.clock``) must name a method of that part's class.
"""
from __future__ import annotations

import ast
import inspect
from pathlib import Path

from cablelink.server.scene.clock import AnimationClock
from cablelink.server.scene.controls import Controls
from cablelink.server.scene.figures import Figures
from cablelink.server.scene.objects import SceneObjects
from cablelink.server.scene.picker import ShaperPicker
from cablelink.server.scene.tap import TapView
from cablelink.server.scene.teacher import TeacherRole

SCENE = Path(inspect.getfile(Controls)).parent
PARTS = {"controls": Controls, "clock": AnimationClock, "figures": Figures, "objects": SceneObjects,
         "picker": ShaperPicker, "tap": TapView, "roles": TeacherRole}
OWNER = {"controls.py": "controls", "clock.py": "clock", "figures.py": "figures", "objects.py": "objects",
         "picker.py": "picker", "tap.py": "tap", "teacher.py": "roles"}


def _part_of(node: ast.AST, aliases: dict) -> str | None:
    """The part ``node`` stands for: ``ex.clock``, ``self.ex.clock``, ``self.clock`` (in the explorer), an alias."""
    if isinstance(node, ast.Name):
        return aliases.get(node.id)
    if isinstance(node, ast.Attribute) and node.attr in PARTS:
        base = node.value
        if isinstance(base, ast.Name) and base.id in ("ex", "explorer"):
            return node.attr
        if isinstance(base, ast.Attribute) and base.attr == "ex" and isinstance(base.value, ast.Name):
            return node.attr
        if isinstance(base, ast.Name) and base.id == "self":
            return node.attr
    return None


def sibling_attributes(path: Path) -> list[str]:
    """``file:line part.name`` for every attribute of a part read or set from another part's module that is not
    a method of that part's class."""
    tree = ast.parse(path.read_text())
    own = OWNER.get(path.name)
    found = []
    for func in ast.walk(tree):
        if not isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        aliases: dict = {}
        for node in ast.walk(func):             # local names bound to a part: clock = ex.clock; a, b = x.a, x.b
            if isinstance(node, ast.Assign):
                for target in node.targets:
                    pairs = (zip(target.elts, node.value.elts) if isinstance(target, ast.Tuple)
                             and isinstance(node.value, ast.Tuple) else [(target, node.value)])
                    for t, v in pairs:
                        part = _part_of(v, {})
                        if isinstance(t, ast.Name) and part is not None:
                            aliases[t.id] = part
        for node in ast.walk(func):
            if isinstance(node, ast.Attribute):
                part = _part_of(node.value, aliases)
                if part is None or part == own:
                    continue
                member = inspect.getattr_static(PARTS[part], node.attr, None)
                if not callable(member):
                    found.append(f"{path.name}:{node.lineno} {part}.{node.attr}")
    return found


def test_no_part_touches_a_siblings_attributes():
    found = [hit for path in sorted(SCENE.glob("*.py")) for hit in sibling_attributes(path)]
    assert found == [], found


def test_the_check_sees_a_siblings_attribute(tmp_path):
    bad = tmp_path / "clock.py"
    bad.write_text("def f(self):\n    ex = self.ex\n    controls = ex.controls\n    return controls.w_show.value, "
                   "self.ex.figures.status, controls.show()\n")
    assert sorted(sibling_attributes(bad)) == ["clock.py:4 controls.w_show", "clock.py:4 figures.status"]
