"""docs/json.md lists every schema that app/serialize.py builds."""

from __future__ import annotations

import ast
from pathlib import Path

import gcs_planner.app.serialize as serialize

DOC = Path(__file__).resolve().parents[3] / "docs" / "json.md"


def test_every_schema_function_is_documented():
    tree = ast.parse(Path(serialize.__file__).read_text(encoding="utf-8"))
    schemas = [n.name for n in tree.body
               if isinstance(n, ast.FunctionDef) and n.name.endswith("_json")]
    assert "plan_json" in schemas and "check_json" in schemas
    headings = {line[3:].strip().strip("`") for line in DOC.read_text().splitlines()
                if line.startswith("## ")}
    assert [s for s in schemas if s not in headings] == []
