"""The package's import structure, read statically (ast over src/, nothing imported): no import
cycles among its modules, and nothing outside the simulator and the evaluation (which drives
it) imports the simulator, so robot-side code runs without MuJoCo.

Every import counts, also one inside a function: a lazy import still ties the modules together
and only hides the cycle until the function runs."""

from __future__ import annotations

import ast
import pathlib

import pytest

SRC = pathlib.Path(__file__).resolve().parents[2] / "src"
PACKAGE = "online_behavior_selection"
SIMULATOR = f"{PACKAGE}.simulation"
# sub-packages allowed to import the simulator: itself, and the episodes that run it
MAY_IMPORT_SIMULATOR = (f"{PACKAGE}.simulation", f"{PACKAGE}.evaluation")


def module_files(src: pathlib.Path = SRC) -> dict[str, pathlib.Path]:
    """Dotted module name -> file, for every module of the package under `src`."""
    modules = {}
    for path in sorted((src / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def imported_modules(name: str, path: pathlib.Path, known: set[str]) -> dict[str, int]:
    """The package's modules that module `name` imports (-> first line), anywhere in the file.

    `from a.b import c` names module a.b.c when that is a module, else a.b; relative imports
    are resolved against the module's own package."""
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    found: dict[str, int] = {}

    def add(target: str, line: int) -> None:
        if target in known and target != name:
            found.setdefault(target, line)

    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            for alias in node.names:
                if f"{origin}.{alias.name}" in known:
                    add(f"{origin}.{alias.name}", node.lineno)
                else:
                    add(origin, node.lineno)
    return found


def import_graph(src: pathlib.Path = SRC) -> dict[str, dict[str, int]]:
    files = module_files(src)
    known = set(files)
    return {name: imported_modules(name, path, known) for name, path in files.items()}


def find_cycle(graph: dict[str, dict[str, int]]) -> list[str] | None:
    """One import cycle as [a, b, ..., a], or None (depth-first search, colouring nodes)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return path[path.index(target) :] + [target]
            if target not in state and (cycle := visit(target)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def simulator_imports(graph: dict[str, dict[str, int]]) -> list[str]:
    """'module:line imports target' for each import of the simulator from outside where allowed."""
    return [
        f"{name}:{line} imports {target}"
        for name, targets in sorted(graph.items())
        if not name.startswith(MAY_IMPORT_SIMULATOR)
        for target, line in sorted(targets.items())
        if target == SIMULATOR or target.startswith(SIMULATOR + ".")
    ]


@pytest.fixture(scope="module")
def graph():
    return import_graph()


def test_the_graph_sees_the_package(graph):
    # a parser that found nothing would pass the rules below vacuously
    assert len(graph) > 50
    assert f"{PACKAGE}.common.config_check" in graph[f"{PACKAGE}.safety.envelope"]
    assert f"{PACKAGE}.simulation.world" in graph[f"{PACKAGE}.simulation.node"]


def test_no_import_cycle(graph):
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_only_the_simulator_and_the_evaluation_import_the_simulator(graph):
    offenders = simulator_imports(graph)
    assert not offenders, "outside simulation/ and evaluation/:\n" + "\n".join(offenders)


def _tree(tmp_path, files):
    for rel, text in files.items():
        path = tmp_path / PACKAGE / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return import_graph(tmp_path)


def test_a_cycle_through_a_lazy_relative_import_is_found(tmp_path):
    graph = _tree(
        tmp_path,
        {
            "__init__.py": "",
            "vision/__init__.py": "",
            "vision/record.py": "def run():\n    from .record_live import go\n",
            "vision/record_live.py": "from .record import run\n",
            "vision/other.py": "from . import record\n",
        },
    )
    assert graph[f"{PACKAGE}.vision.other"] == {f"{PACKAGE}.vision.record": 1}
    assert find_cycle(graph) == [
        f"{PACKAGE}.vision.record",
        f"{PACKAGE}.vision.record_live",
        f"{PACKAGE}.vision.record",
    ]


def test_an_acyclic_tree_has_no_cycle(tmp_path):
    graph = _tree(
        tmp_path,
        {"__init__.py": "", "a.py": "import online_behavior_selection.b\n", "b.py": "x = 1\n"},
    )
    assert graph[f"{PACKAGE}.a"] == {f"{PACKAGE}.b": 1}
    assert find_cycle(graph) is None


def test_a_robot_side_import_of_the_simulator_is_named(tmp_path):
    graph = _tree(
        tmp_path,
        {
            "__init__.py": "",
            "simulation/__init__.py": "",
            "simulation/world.py": "",
            "evaluation/__init__.py": "",
            "evaluation/episode.py": "from ..simulation.world import World\n",
            "safety/__init__.py": "",
            "safety/envelope.py": "\n\ndef f():\n    from ..simulation import world\n",
        },
    )
    assert simulator_imports(graph) == [
        f"{PACKAGE}.safety.envelope:4 imports {PACKAGE}.simulation.world"
    ]
