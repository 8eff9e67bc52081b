"""The layers import downwards only (docs/architecture.md), the CLI only the application
layer, and no module of the package imports itself back through others when it loads."""

from __future__ import annotations

import ast
from collections.abc import Iterable, Iterator
from pathlib import Path

import gcs_planner

PACKAGE = Path(gcs_planner.__file__).resolve().parent
# what the CLI may import of the library besides gcs_planner.app and itself
CLI_ALLOWED = {"gcs_planner", "gcs_planner.errors", "gcs_planner.progress",
               "gcs_planner.console"}
# docs/architecture.md: terrain -> planning -> vehicles -> mission -> link -> app -> cli.
# Each package and top-level module sits on one layer and imports only its own layer and
# those below. The top-level modules and the packages the arrow leaves out:
LAYERS: tuple[frozenset[str], ...] = (
    # the base every layer may use: the package's version, the error family, progress
    # events, atomic files, the route frame, the numba wrapper, executors, parameter files,
    # the MAVLink numbers vehicles/ and mission/ share, the request tables' key checks
    frozenset({"", "errors", "progress", "fileio", "geo", "jit", "executors",
               "param_files", "mavlink_ids", "toml_keys"}),
    # the ground, and the zones over it (geometry both)
    frozenset({"terrain", "airspace"}),
    # the planners: routes (CGSA) and survey lines, both over the ground
    frozenset({"planning", "survey"}),
    # the pre-flight limits and verdict judge a vehicle's state by its airframe
    frozenset({"vehicles", "preflight"}),
    # the request (planning options, pre-flight limits, mission options), the mission
    # checks and the figures work on missions
    frozenset({"mission", "request", "mission_lint", "plot"}),
    # the fleet (requests, timing, schedule) plans missions for many vehicles, beside link
    frozenset({"link", "fleet"}),
    # the public pytest plugin drives the link and the simulator like the application does;
    # the map page draws what the application judged
    frozenset({"app", "testing", "mapview"}),
    # the console script's entry runs the CLI
    frozenset({"cli", "console", "__main__"}),
)


def _is_type_checking(test: ast.expr) -> bool:
    return ((isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _import_nodes(nodes: Iterable[ast.AST], *, typing: bool, functions: bool
                  ) -> Iterator[ast.Import | ast.ImportFrom]:
    """The import statements among ``nodes`` and inside them; without ``typing`` not those
    of ``if TYPE_CHECKING:`` blocks (imports for annotations only), without ``functions``
    not those in function bodies (they run when called, not when the module loads)."""
    for node in nodes:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If) and _is_type_checking(node.test) and not typing:
            yield from _import_nodes(node.orelse, typing=typing, functions=functions)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not functions:
            continue
        else:
            yield from _import_nodes(ast.iter_child_nodes(node), typing=typing,
                                     functions=functions)


def _imports(path: Path, *, typing: bool = True, functions: bool = True) -> set[str]:
    """Every name ``path`` imports (``from m import x`` gives ``m`` and ``m.x``, or only
    ``m.x`` when that is a module: its parents load as they do for ``import m.x``); with
    ``typing`` also in ``if TYPE_CHECKING:`` blocks, with ``functions`` also inside
    functions."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    module = _module(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in _import_nodes(tree.body, typing=typing, functions=functions):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
            continue
        base = node.module or ""
        if node.level:  # relative: from the module's own package upwards
            parts = package.split(".")
            base = ".".join([*parts[:len(parts) - node.level + 1], *filter(None, [base])])
        for alias in node.names:  # ``from m import sub`` loads m.sub as ``import m.sub`` does
            found.update({f"{base}.{alias.name}"} if f"{base}.{alias.name}" in MODULES
                         else {base, f"{base}.{alias.name}"})
    return found


def _own_module(name: str) -> str | None:
    """The package's module ``name`` is or lies in (``gcs_planner.x.Y`` -> ``gcs_planner.x``
    when Y is a name of it); None outside the package."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _layer(module: str) -> int:
    unit = module.split(".")[1] if "." in module else ""
    for index, members in enumerate(LAYERS):
        if unit in members:
            return index
    raise AssertionError(f"{module} is on no layer: put gcs_planner.{unit} in LAYERS")


def test_every_package_imports_only_its_layer_and_those_below():
    for module, path in MODULES.items():
        layer = _layer(module)
        for name in sorted(_imports(path, typing=False)):
            target = _own_module(name)
            if target is not None:
                assert _layer(target) <= layer, (
                    f"{module} (layer {layer}) imports {name} (layer {_layer(target)})")


def test_vehicles_hold_facts_and_import_nothing_of_mission():
    for path in sorted((PACKAGE / "vehicles").rglob("*.py")):
        for name in _imports(path):
            assert not name.startswith("gcs_planner.mission"), f"{_module(path)} imports {name}"


def test_the_cli_imports_only_the_application_layer():
    for path in sorted((PACKAGE / "cli").rglob("*.py")):
        for name in _imports(path):
            if not name.startswith("gcs_planner"):
                continue
            top = name.split(".")[:2]
            assert (".".join(top) in ("gcs_planner.app", "gcs_planner.cli")
                    or name in CLI_ALLOWED
                    or name.rsplit(".", 1)[0] in CLI_ALLOWED), f"{_module(path)} imports {name}"


def test_no_module_imports_itself_back_when_it_loads():
    """The imports that run when a module loads (not in functions, not for annotations)
    make no cycle anywhere in the package."""
    graph: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        targets = {_own_module(n) for n in _imports(path, typing=False, functions=False)}
        graph[module] = {t for t in targets if t is not None and t != module}
    state: dict[str, int] = {}

    def visit(module: str, trail: tuple[str, ...]) -> None:
        if state.get(module) == 2:
            return
        assert state.get(module) != 1, "import cycle: " + " -> ".join((*trail, module))
        state[module] = 1
        for target in sorted(graph[module]):
            visit(target, (*trail, module))
        state[module] = 2

    for module in sorted(graph):
        visit(module, ())
