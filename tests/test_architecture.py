"""The package's import graph: its folders are floors, no cycle but the declared plugin loop, and no private
name crosses a module.

Every module of boxpush is parsed with `ast`; its imports are the ``import`` and ``from ...
import`` statements anywhere in it (inside functions too) and its ``importlib.import_module``
calls (those under ``if TYPE_CHECKING:`` never run and are left out). A call with a
computed name is allowed only in the modules of `DYNAMIC`, whose targets the test reads
from their code.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "boxpush"
PLUGIN_LOOP = {("boxpush.learners.registry", "boxpush.learners")}
"""The declared plugin loop: the registry loads the learners (`boxpush.learners.load_builtins`)
on its first look-up, and each learner module registers itself with the registry. These
edges, and those of `boxpush.learners` to its own learner modules, are the only way back."""
FLOORS = (
    ("checks", "safeio", "arguments", "scene", "config", "config_checks"),
    ("engine",),
    ("learners",),
    ("rounds", "training", "evaluation", "env", "env_spaces", "env_render"),
    ("io",),
    ("judge", "study"),
    ("figures",),
    ("cli",),
    ("__init__", "__main__"),
)
"""The top-level parts of boxpush (its folders and top-level modules) as floors, low to high: an
import never climbs to a higher floor (function-level and lazy imports included); parts of one
floor may import each other (no cycle: `test_no_import_cycle_but_the_declared_plugin_loop`).

0. ``checks``, ``safeio``, ``arguments``, ``scene``, ``config``, ``config_checks``: what a valid number, file, JSON
   and command-line argument are, a map, and `Config`, the paper's parameters; making a config
   loads nothing above (no learner, no engine, no numba, no pymunk: the learners' parameters are
   checked when a learner is made).
1. ``engine``: the worlds, pymunk behind one door, the state code, the reward, the fused loop.
2. ``learners``: the protocol, the registry and one module per learner, each on the engine.
3. ``rounds``, ``training``, ``evaluation``, ``env`` (with ``env_spaces`` and ``env_render``): the rounds of Sec. V
   (training, testing) and the PettingZoo environment, each a user of the engine and the learners; none
   writes files.
4. ``io``: file formats, run folders, the results cache and the table store; they read and
   write what training makes (a checkpoint is a `Trainer`'s state), so they sit above it.
5. ``judge``, ``study``: the experiments and the verdict rules over their results.
6. ``figures``: tables and plots of the studies' results (and the renderer of a round).
7. ``cli``: the command line over everything below.
8. ``__init__`` (the package's lazy public API, `_EXPORTS`) and ``__main__``: above everything.

The one exception is `PLUGIN_LOOP`, the registry's lazy load of the learner modules: it stays
inside the learners' floor (so no climb needs excusing), and it is the only way back there."""
DYNAMIC = {"boxpush", "boxpush.learners", "boxpush.cli.app"}
"""Modules that import by a computed name: the package's lazy public API (`_EXPORTS`), the
learners' loader and the command line's lazily imported commands (`_command`)."""


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    return ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)


MODULES = {module_name(p): p for p in sorted(ROOT.rglob("*.py")) if "__pycache__" not in p.parts}


def _resolve(module: str, is_package: bool, level: int, target: str | None) -> str:
    here = module if is_package else module.rpartition(".")[0]
    base = here.split(".")[: len(here.split(".")) - level + 1]
    return ".".join(base + ([target] if target else []))


def _exports(tree: ast.Module) -> dict[str, tuple[str, ...]]:
    """A lazy API's `_EXPORTS`: module -> the names it gives."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "_EXPORTS" for t in node.targets):
            return ast.literal_eval(node.value)
    return {}


def imports_of(module: str) -> list[tuple[str, str | None, bool]]:
    """(imported module, name imported from it or None, at module level) of every import."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    top = {id(n) for n in tree.body}
    typing_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If)
                   and getattr(block.test, "id", getattr(block.test, "attr", "")) == "TYPE_CHECKING"
                   for n in ast.walk(block)}  # never run: annotations only
    out = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, None, id(node) in top) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, is_package, node.level, node.module) if node.level else node.module or ""
            for a in node.names:
                full = f"{target}.{a.name}"
                if full in MODULES:  # `from . import kernels`: the module itself
                    out.append((full, None, id(node) in top))
                else:
                    out.append((target, a.name, id(node) in top))
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) == "import_module":
            arg = node.args[0] if node.args else None
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                name = arg.value
                if name.startswith("."):
                    level = len(name) - len(name.lstrip("."))
                    name = _resolve(module, is_package, level, name.lstrip(".") or None)
                out.append((name, None, False))
            elif module not in DYNAMIC:
                raise AssertionError(f"{module}: import_module with a computed name; declare it in DYNAMIC")
    if module == "boxpush":
        out += [(f"boxpush.{m}", None, False) for m in _exports(tree)]
    elif module == "boxpush.learners":
        out += [(f"boxpush.learners.{m}", None, False) for m in _exports(tree)]
        out += [(m, None, False) for m in MODULES if m.startswith("boxpush.learners.")]  # load_builtins
    elif module == "boxpush.cli.app":
        out += [(f"boxpush.{c.args[0].value}", None, False) for c in ast.walk(tree)
                if isinstance(c, ast.Call) and getattr(c.func, "id", "") == "_command"]
    return [(m, n, t) for m, n, t in out if m == "boxpush" or m.startswith("boxpush.")]


def _packages_of(module: str) -> set[str]:
    parts = module.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def graph() -> dict[str, set[str]]:
    """module -> the package modules it imports: a package's __init__ runs first, so importing
    boxpush.a.b runs boxpush.a too (unless the importer is inside boxpush.a, which has run)."""
    g = {}
    for module in MODULES:
        deps = set()
        for target, _, _ in imports_of(module):
            deps |= ({target} | _packages_of(target)) - _packages_of(module)
        g[module] = (deps & set(MODULES)) - {module}
    return g


def test_every_lazy_import_resolves_to_a_module():
    """Each import_module target and lazily imported command names a module of the package."""
    for module in MODULES:
        for target, _name, _ in imports_of(module):
            assert target in MODULES or target == "boxpush", (module, target)


def test_no_import_cycle_but_the_declared_plugin_loop():
    """Without the registry's lazy load of the learners, the import graph (function-level and lazy imports
    included) has no cycle; those plugin edges are function-level only."""
    g = graph()
    for module in g:
        for target, _, at_top in imports_of(module):
            if (module, target) in PLUGIN_LOOP or (module == "boxpush.learners" and target.startswith(module + ".")):
                assert not at_top, f"{module} imports {target} at load time: the plugin loop must be lazy"
    for a, b in PLUGIN_LOOP:
        g[a].discard(b)
    g["boxpush.learners"] = {d for d in g["boxpush.learners"] if not d.startswith("boxpush.learners.")}
    g.pop("boxpush")  # the public API's lazy names: importing boxpush loads none of them
    for deps in g.values():
        deps.discard("boxpush")
    state: dict[str, int] = {}

    def visit(n, stack):
        state[n] = 1
        for d in sorted(g.get(n, ())):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*stack, n, d]))
            if d not in state:
                visit(d, [*stack, n])
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n, [])
    assert "boxpush.learners.registry" in g["boxpush.training"]  # the test sees what it should


def part_of(module: str) -> str:
    """The top-level part of boxpush a module belongs to: ``boxpush.io.cache`` -> ``io``; the
    package itself -> ``__init__``."""
    return module.split(".")[1] if "." in module else "__init__"


def floor_of(part: str) -> int:
    for level, parts in enumerate(FLOORS):
        if part in parts:
            return level
    raise AssertionError(f"boxpush.{part} is on no floor: add it to FLOORS (tests/test_architecture.py)")


def test_every_part_of_the_package_is_on_a_floor():
    """Each top-level module and folder of boxpush is on one floor of `FLOORS`."""
    parts = {part_of(m) for m in MODULES}
    assert {"checks", "config", "engine", "learners", "io", "study", "figures", "cli"} <= parts
    assert sum(part in floor for floor in FLOORS for part in parts) == len(parts)
    for part in parts:
        floor_of(part)


def test_no_import_climbs_a_floor():
    """No module imports a module of a higher floor than its own (`FLOORS`), at load time, in a function or
    by `import_module`, but the declared plugin loop (a name the package's ``__init__`` defines itself, such
    as ``__version__``, is no climb: that module always runs first, and none of its lazy names is taken)."""
    lazy = {n for names in _exports(ast.parse(MODULES["boxpush"].read_text(encoding="utf-8"))).values() for n in names}
    climbs = []
    for module in MODULES:
        for target, name, at_top in imports_of(module):
            if (module, target) in PLUGIN_LOOP:
                continue
            if target == "boxpush" and name is not None and name not in lazy:
                continue  # a name the package defines itself (``__version__``): it ran first, this loads nothing
            if floor_of(part_of(target)) > floor_of(part_of(module)):
                where = "at load time" if at_top else "in a function"
                climbs.append(f"{module} (floor {floor_of(part_of(module))}) imports {target} "
                              f"(floor {floor_of(part_of(target))}) {where}")
    assert not climbs, "\n".join(sorted(set(climbs)))
    assert floor_of(part_of("boxpush.training")) > floor_of("engine")  # the test sees what it should
    assert "boxpush.engine.fused" in {t for t, _, _ in imports_of("boxpush.rounds")}


def loaded_by(statement: str) -> list[str]:
    """The modules a fresh interpreter has loaded after running `statement` (no timeout: a slow machine
    takes longer, never fails)."""
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT.parent)
    assert got.returncode == 0, got.stderr
    return got.stdout.split()


def test_making_a_config_loads_nothing_above_its_floor():
    """`import boxpush.config` and making configs (learner parameters and a learner's name included) load
    no module of boxpush.engine or boxpush.learners, no numba and no pymunk."""
    loaded = loaded_by("from boxpush.config import Config; Config(); "
                       "Config(algorithm='lenient', params={'lenient_theta': 2.0}).to_dict()")
    assert "boxpush.config" in loaded
    above = [m for m in loaded if m.startswith(("boxpush.engine", "boxpush.learners", "numba", "pymunk"))]
    assert not above, above


def test_importing_the_env_loads_no_study_judge_figures_pandas_or_scipy():
    """`import boxpush.env` loads neither pandas nor scipy nor any module of boxpush.study, boxpush.judge or
    boxpush.figures: the environment is on the training floor. (numba's own import loads scipy, to check
    its version; so scipy is counted as what `import boxpush.env` adds to an interpreter that has numba.)"""
    with_numba = set(loaded_by("import numba"))
    loaded = loaded_by("import numba; import boxpush.env")
    assert "boxpush.env" in loaded and "numba" in with_numba
    above = [m for m in loaded if (m.split(".")[0] in ("pandas", "scipy") and m not in with_numba)
             or m.startswith(("boxpush.study", "boxpush.judge", "boxpush.figures"))]
    assert not above, above[:20]


def test_no_private_name_is_imported_from_another_module():
    """No module imports an underscore name of another module of the package (dunder names aside): what is
    used elsewhere is public."""
    crossing = []
    for module in MODULES:
        for target, name, _ in imports_of(module):
            if name and name.startswith("_") and not name.startswith("__"):
                crossing.append(f"{module}: from {target} import {name}")
    assert not crossing, "\n".join(crossing)


def test_no_private_name_of_an_imported_module_is_used():
    """No module reads ``module._name`` of a package module it imported (``from . import kernels``,
    then ``kernels._wide_max``)."""
    crossing = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        is_package = path.name == "__init__.py"
        bound = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = _resolve(module, is_package, node.level, node.module) if node.level else node.module or ""
                bound |= {a.asname or a.name: f"{target}.{a.name}" for a in node.names
                          if f"{target}.{a.name}" in MODULES}
            elif isinstance(node, ast.Import):
                bound |= {a.asname: a.name for a in node.names if a.asname and a.name in MODULES}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound
                    and node.attr.startswith("_") and not node.attr.startswith("__")
                    and bound[node.value.id] != module):
                crossing.append(f"{module}: {bound[node.value.id]}.{node.attr}")
    assert not crossing, "\n".join(sorted(set(crossing)))


TESTS = ROOT.parent / "tests"
PRIVATE_PATH = re.compile(r"boxpush(\.\w+)*[.:]_(?!_)\w*")  # "boxpush.x._y" (monkeypatch), "boxpush.x:_y" (entry point)


def private_reads_in_test(path: Path) -> list[str]:
    """The package's underscore names a test file reads: one imported (``from boxpush.x import _y``), an
    attribute of a name imported from the package (``fused._y``, ``FusedLoop._y``, after ``from boxpush.engine
    import fused`` or ``from boxpush.engine.fused import FusedLoop``; ``setattr(fused, "_y", ...)`` too), or
    a dotted string naming one."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found, bound = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and not node.level and (node.module or "") in MODULES:
            for a in node.names:
                bound[a.asname or a.name] = f"{node.module}.{a.name}"
                if a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"from {node.module} import {a.name}")
        elif isinstance(node, ast.Import):
            bound |= {a.asname: a.name for a in node.names if a.asname and a.name in MODULES}
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and PRIVATE_PATH.fullmatch(node.value):
            found.append(node.value)
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            found.append(f"{bound[node.value.id]}.{node.attr}")
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "setattr" and len(node.args) > 1
              and isinstance(node.args[0], ast.Name) and node.args[0].id in bound
              and isinstance(node.args[1], ast.Constant) and str(node.args[1].value).startswith("_")
              and not str(node.args[1].value).startswith("__")):  # monkeypatch.setattr(training, "_x", ...)
            found.append(f"{bound[node.args[0].id]}.{node.args[1].value}")
    return [f"{path.relative_to(TESTS.parent)}: {f}" for f in found]


def test_tests_read_no_private_name_of_the_package():
    """The tests pin the package through its public names: none imports or reads an underscore name of a
    boxpush module or of what it imported from one (see `private_reads_in_test`)."""
    found = [f for path in sorted(TESTS.rglob("*.py")) for f in private_reads_in_test(path)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize("folder", ["engine", "learners", "io", "study", "figures", "cli"])
def test_each_folder_is_a_documented_package(folder):
    """Each concern's folder is a package whose docstring says what it holds."""
    init = ROOT / folder / "__init__.py"
    assert ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))


MAX_LINES = 400
"""The house's limit on a module's length (CONTRIBUTING.md), in lines as ``wc -l`` counts them."""
LONG_MODULES: dict[str, str] = {}
"""Modules of boxpush kept over `MAX_LINES` on purpose (path under boxpush/ -> the reason); an entry
leaves once its module is split."""


def test_no_module_is_longer_than_400_lines_but_those_allowed_with_a_reason():
    """No module of boxpush exceeds `MAX_LINES` lines unless `LONG_MODULES` names it, and every entry there is long."""
    lengths = {path.relative_to(ROOT).as_posix(): path.read_text(encoding="utf-8").count("\n")
               for path in MODULES.values()}
    long = {path: n for path, n in lengths.items() if n > MAX_LINES}
    unexplained = sorted(f"boxpush/{path}: {n} lines" for path, n in long.items() if path not in LONG_MODULES)
    assert not unexplained, ("over the house's 400 lines: split these along a seam of their concern, or give "
                             "the reason in LONG_MODULES:\n" + "\n".join(unexplained))
    stale = sorted(f"boxpush/{path}: {lengths.get(path, 0)} lines" for path in LONG_MODULES if path not in long)
    assert not stale, "no longer over 400 lines (or gone): remove from LONG_MODULES:\n" + "\n".join(stale)
    assert all(reason.strip() for reason in LONG_MODULES.values())
