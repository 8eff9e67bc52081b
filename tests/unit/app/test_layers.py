"""The layers import downwards only: terrain and planning nothing above them, the CLI only
the application layer, and the application layer has no cycles."""

from __future__ import annotations

import ast
from pathlib import Path

import gcs_planner

PACKAGE = Path(gcs_planner.__file__).resolve().parent
# what the CLI may import of the library besides gcs_planner.app and itself
CLI_ALLOWED = {"gcs_planner", "gcs_planner.errors", "gcs_planner.progress",
               "gcs_planner.console"}
# docs/DESIGN order: terrain -> planning -> mission -> vehicles/link -> app -> cli
LAYERS = ("terrain", "planning", "mission", "vehicles", "link", "app", "cli")


def _imports(path: Path, *, typing: bool = True) -> set[str]:
    """Every module ``path`` imports at any level; with ``typing`` also in ``if
    TYPE_CHECKING:`` blocks (imports for annotations only, which make no cycle)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    if not typing:
        for node in ast.walk(tree):
            if (isinstance(node, ast.If) and isinstance(node.test, ast.Name)
                    and node.test.id == "TYPE_CHECKING"):
                node.body = []
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def _module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_terrain_and_planning_import_no_layer_above_them():
    for layer in ("terrain", "planning"):
        above = {f"gcs_planner.{name}" for name in LAYERS[LAYERS.index(layer) + 1:]}
        for path in sorted((PACKAGE / layer).rglob("*.py")):
            module = _module(path)
            for name in _imports(path):
                top = ".".join(name.split(".")[:2])
                assert top not in above, f"{module} imports {name}"


def test_the_cli_imports_only_the_application_layer():
    for path in sorted((PACKAGE / "cli").rglob("*.py")):
        for name in _imports(path):
            if not name.startswith("gcs_planner"):
                continue
            top = name.split(".")[:2]
            assert (".".join(top) in ("gcs_planner.app", "gcs_planner.cli")
                    or name in CLI_ALLOWED
                    or name.rsplit(".", 1)[0] in CLI_ALLOWED), f"{_module(path)} imports {name}"


def test_the_application_layer_has_no_import_cycle():
    modules = {_module(p): p for p in (PACKAGE / "app").rglob("*.py")}
    graph = {}
    for module, path in modules.items():
        names = _imports(path, typing=False)
        graph[module] = {n for n in names | {n.rsplit(".", 1)[0] for n in names}
                         if n in modules and n not in (module, "gcs_planner.app")}
    state: dict[str, int] = {}

    def visit(module: str, trail: tuple[str, ...]) -> None:
        if state.get(module) == 2:
            return
        assert state.get(module) != 1, " -> ".join((*trail, module))
        state[module] = 1
        for target in graph[module]:
            visit(target, (*trail, module))
        state[module] = 2

    for module in graph:
        visit(module, ())
