"""docs/json.md lists every schema that the app/serialize/ package builds, and the package
re-exports each one (``serialize.plan_json(...)``)."""

from __future__ import annotations

import ast
from pathlib import Path

import gcs_planner.app.serialize as serialize

DOC = Path(__file__).resolve().parents[3] / "docs" / "json.md"
PACKAGE = Path(serialize.__file__).resolve().parent


def _schemas() -> list[str]:
    """Every top-level ``*_json`` function of every module of the package."""
    found: list[str] = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += [n.name for n in tree.body
                  if isinstance(n, ast.FunctionDef) and n.name.endswith("_json")]
    return found


def test_every_schema_function_is_documented():
    schemas = _schemas()
    assert "plan_json" in schemas and "check_json" in schemas
    headings = {line[3:].strip().strip("`") for line in DOC.read_text().splitlines()
                if line.startswith("## ")}
    assert [s for s in schemas if s not in headings] == []


def test_every_schema_function_is_exported_by_the_package():
    schemas = _schemas()
    assert len(schemas) == len(set(schemas)), "two modules define the same schema"
    assert [s for s in schemas if s not in serialize.__all__] == []
    assert all(callable(getattr(serialize, s)) for s in schemas)
