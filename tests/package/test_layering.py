"""Layering (issue 13): the solver imports no front end, and the command line starts without the heavy parts."""
from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _loaded_after(code: str) -> set:
    probe = code + "\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120, check=True)
    return set(json.loads(r.stdout.strip().splitlines()[-1]))


def test_the_solver_imports_no_front_end():
    mods = _loaded_after("import cablelink.solver.frequencies, cablelink.solver.simulation, cablelink.solver.calibration, "
                         "cablelink.solver.shaping, cablelink.solver.records, cablelink.solver.identification, "
                         "cablelink.solver.segmented, cablelink.solver.fem, cablelink.solver.synthetic")
    for front in ("fastapi", "viser", "plotly", "uvicorn", "starlette", "cablelink.server"):
        assert not any(m == front or m.startswith(front + ".") for m in mods), front


def test_the_command_line_parser_loads_no_scipy_optimize_stats_or_server_frameworks():
    """`cablelink --help` builds every command's parser: none of them may pull in what only running needs."""
    mods = _loaded_after("import cablelink.server.cli as cli; cli.build_parser()")
    for heavy in ("scipy.optimize", "scipy.stats", "fastapi", "viser", "plotly", "uvicorn"):
        assert heavy not in mods, heavy


def test_help_imports_no_command_and_freq_no_scipy():
    """`cablelink --help` imports no command's module, nor numpy; `cablelink freq` loads no scipy at all (its one
    root, the buckling pretension, is solver/roots.py's) and none of the other commands' solvers."""
    run = "import cablelink.server.cli as cli, contextlib, io\nwith contextlib.redirect_stdout(io.StringIO()):\n    {}"
    helped = _loaded_after(run.format("try:\n        cli.main(['--help'])\n    except SystemExit:\n        pass"))
    assert not any(m.startswith("cablelink.server.commands.") for m in helped)
    assert "cablelink.solver.frequencies" not in helped and "numpy" not in helped
    freq = _loaded_after(run.format("assert cli.main(['freq', '--scenario', 'tang2021-steel']) == 0"))
    assert "cablelink.solver.frequencies" in freq          # (the probe did run the command)
    for heavy in ("scipy", "cablelink.solver.simulation", "cablelink.solver.shaping", "cablelink.solver.calibration",
                  "cablelink.solver.records", "cablelink.server.commands.simulate", "tqdm"):
        assert not any(m == heavy or m.startswith(heavy + ".") for m in freq), heavy


def _blas_variable_after(argv: list, env: dict) -> str:
    probe = ("import contextlib, io, os, sys\nimport cablelink.server.cli as cli\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n"
             f"    cli.main({argv!r})\n"
             "print(os.environ.get('OPENBLAS_NUM_THREADS'), 'numpy' in sys.modules)")
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120, check=True,
                       env={**clean, **env})
    return r.stdout.split()[-2:]


def test_freq_pins_one_blas_thread_unless_the_user_chose():
    """`freq` sets one BLAS thread before numpy loads; a user's setting wins; `calibrate` keeps the threads."""
    assert _blas_variable_after(["freq"], {}) == ["1", "True"]
    assert _blas_variable_after(["freq"], {"OMP_NUM_THREADS": "2"}) == ["None", "True"]      # the user's choice kept
    assert _blas_variable_after(["calibrate", "/nonexistent.toml"], {}) == ["None", "True"]


# --------------------------------------------------------------------------
# The static picture (issue 22 item 4): every module's imports read from its source (ast, including the imports
# inside functions, which run sooner or later), no cycle among cablelink's modules, solver/ below server/, no
# module over MAX_MODULE_LINES. Imports under ``if TYPE_CHECKING:`` are left out: they never run, so they tie
# no import order (an annotation may name a class of a module that imports this one).

#: the longest a module of the package may be [lines]
MAX_MODULE_LINES = 600
#: modules allowed over the limit while they are being split, each with its reason; an entry whose module is gone
#: or short again fails (it must not outlive its reason). None left since issue 22's splits.
LONG_MODULES_BEING_SPLIT: dict[str, str] = {}
#: the folders of the package's code (the repository's root is the package's directory)
CODE_FOLDERS = ("solver", "server")


def package_modules(root: Path) -> dict[str, Path]:
    """``{"cablelink.solver.records.lvm": path}`` for every module of the package under ``root``."""
    files = [root / "__init__.py"] + [p for top in CODE_FOLDERS for p in sorted((root / top).rglob("*.py"))]
    modules = {}
    for path in files:
        if not path.is_file():
            continue
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(["cablelink", *parts])] = path
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(tree: ast.AST):
    """Every Import and ImportFrom of a module, at any depth, but those under ``if TYPE_CHECKING:``."""
    todo = [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        children = node.orelse if isinstance(node, ast.If) and _is_type_checking(node.test) else \
            list(ast.iter_child_nodes(node))
        todo.extend(children)


def import_graph(root: Path) -> dict[str, set[str]]:
    """``{module: the package's modules it imports}``; ``from pkg import name`` is an arrow to the submodule
    ``pkg.name`` when there is one, else to ``pkg`` itself."""
    modules = package_modules(root)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets: set[str] = set()
        with warnings.catch_warnings():       # a docstring's invalid escape is not this test's business
            warnings.simplefilter("ignore")
            tree = ast.parse(path.read_text(), str(path))
        for node in _import_nodes(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    # ``import a.b.c`` runs a, a.b and a.b.c: the arrow goes to the deepest module of ours
                    parts = alias.name.split(".")
                    found = [".".join(parts[:k]) for k in range(len(parts), 0, -1) if ".".join(parts[:k]) in modules]
                    targets.update(found[:1])
                continue
            if node.level:
                base_parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in modules:
                    targets.add(sub)
                elif base in modules:
                    targets.add(base)
        targets.discard(name)
        graph[name] = targets
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (``[a, b, ..., a]``) through every strongly connected set of modules (Tarjan's algorithm,
    then the shortest way back to its first module), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:          # the package's import depth is small: recursion is fine here
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    cycles = []
    for component in components:
        inside, start = set(component), component[0]
        came_from: dict[str, str] = {}
        frontier = [start]
        while frontier and start not in came_from:            # breadth first from start back to start
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & inside):
                    if w not in came_from:
                        came_from[w] = v
                        nxt.append(w)
            frontier = nxt
        path, v = [start], came_from[start]
        while v != start:
            path.append(v)
            v = came_from[v]
        cycles.append([start, *reversed(path[1:]), start])
    return sorted(cycles)


def layering_problems(root: Path, long_allowed=None) -> list[str]:
    """What breaks the package's layering under ``root``, one line each: cycles (named module by module),
    an arrow from solver/ to server/, a module over :data:`MAX_MODULE_LINES` not in ``long_allowed``, an entry
    of ``long_allowed`` that no longer applies."""
    long_allowed = LONG_MODULES_BEING_SPLIT if long_allowed is None else long_allowed
    graph = import_graph(root)
    problems = ["import cycle: " + " -> ".join(cycle) for cycle in import_cycles(graph)]
    problems += [f"solver imports server: {m} -> {t}" for m, ts in sorted(graph.items())
                 if m.startswith("cablelink.solver") for t in sorted(ts) if t.startswith("cablelink.server")]
    for name, path in package_modules(root).items():
        rel = path.relative_to(root).as_posix()
        n = len(path.read_text().splitlines())
        if n > MAX_MODULE_LINES and rel not in long_allowed:
            problems.append(f"module over {MAX_MODULE_LINES} lines: {rel} has {n}")
    for rel, who in sorted(long_allowed.items()):
        path = root / rel
        if not path.is_file() or len(path.read_text().splitlines()) <= MAX_MODULE_LINES:
            problems.append(f"allowed long module no longer long (remove it from the list): {rel} ({who})")
    return problems


def test_no_cycle_no_upward_import_no_long_module():
    assert len(package_modules(ROOT)) > 100                  # the whole package was read
    assert layering_problems(ROOT) == []


def _plant(tmp_path: Path, files: dict[str, str]) -> Path:
    """A small package tree under tmp_path: ``{"solver/a.py": source}``."""
    for rel, text in {"__init__.py": "", "solver/__init__.py": "", "server/__init__.py": "", **files}.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    return tmp_path


def test_a_planted_cycle_is_named_module_by_module_also_through_a_function_and_a_package(tmp_path):
    root = _plant(tmp_path, {
        "solver/a.py": "from .b import f\n",
        "solver/b.py": "def f():\n    from cablelink.solver import c\n",      # inside a function: still an arrow
        "solver/c.py": "from . import a\n",
        "server/p/__init__.py": "from .hub import Hub\n",
        "server/p/hub.py": "from ..proc import code\n",
        "server/proc.py": "def start():\n    from .p import Hub\n",           # to the package's face: its __init__
        "server/ok.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .proc import start\n",
        "server/proc2.py": "from . import ok\n",
    })
    assert layering_problems(root, {}) == [
        "import cycle: cablelink.server.p -> cablelink.server.p.hub -> cablelink.server.proc -> cablelink.server.p",
        "import cycle: cablelink.solver.a -> cablelink.solver.b -> cablelink.solver.c -> cablelink.solver.a",
    ]


def test_a_planted_upward_import_and_long_module_are_named(tmp_path):
    root = _plant(tmp_path, {
        "solver/a.py": "import cablelink.server.app\n",
        "server/app.py": "x = 1\n" * (MAX_MODULE_LINES + 1),
        "server/short.py": "x = 1\n" * MAX_MODULE_LINES,
    })
    assert layering_problems(root, {}) == [
        "solver imports server: cablelink.solver.a -> cablelink.server.app",
        f"module over {MAX_MODULE_LINES} lines: server/app.py has {MAX_MODULE_LINES + 1}",
    ]
    assert layering_problems(root, {"server/app.py": "someone"}) == [
        "solver imports server: cablelink.solver.a -> cablelink.server.app"]
    assert layering_problems(root, {"server/short.py": "someone"})[-1] == \
        "allowed long module no longer long (remove it from the list): server/short.py (someone)"
