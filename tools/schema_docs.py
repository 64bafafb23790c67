"""The "JSON output" page of the documentation: the convention of every ``--json`` and, per
subcommand, a table of the fields of its JSON Schema (``src/twistkit/cli/schemas``).

Called by ``tools/docs_hooks.py`` (:func:`page`); also runnable on its own:
``python tools/schema_docs.py > json.md``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from twistkit.cli.schemas import SCHEMA_NAMES

ROOT = Path(__file__).resolve().parents[1]
SCHEMAS = ROOT / "src" / "twistkit" / "cli" / "schemas"
#: Where the page is generated in the site.
PAGE = "reference/json-output.md"
#: The order of the subcommands on the page: every subcommand with a schema, in the order
#: of the package's list (so that a schema added there appears here).
ORDER = SCHEMA_NAMES

CONVENTION = """\
Every subcommand with `--json` prints one JSON document on stdout, described by a JSON
Schema (draft 2020-12) shipped with the package: `twistkit/cli/schemas/<command>.schema.json`,
read by `twistkit.cli.schemas.load_schema("<command>")`. One convention holds for all of them:

- numbers are JSON numbers; a value that is undefined or infinite (the period of a state that
  does not rotate, a gain that does not exist) is `null`, never a string such as `"inf"`;
- the coordinates of a grid `START:STOP:COUNT` (both ends included, the one range syntax of
  every flag, `--seeds` included) are the decimal values typed: `0:1:11` gives `0.3`, not
  `0.30000000000000004`, so `ds.sel(b1=0.3)` selects a point of a sweep store exactly;
- `method` names the integrator that ran;
- every field is defined once, in its schema's description (the tables below).

A field marked *required* is always present; the others appear when the option that makes
them is given.
"""


def _type(node: dict[str, Any]) -> str:
    t = node.get("type", "any")
    names = t if isinstance(t, list) else [t]
    if "array" in names and isinstance(node.get("items"), dict):
        inner = _type(node["items"])
        names = [f"array of {inner}" if n == "array" else n for n in names]
    return " or ".join(names)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _rows(node: dict[str, Any], prefix: str = "") -> list[str]:
    rows = []
    required = set(node.get("required", []))
    for name, sub in (node.get("properties") or {}).items():
        mark = " (*required*)" if name in required else ""
        rows.append(f"| `{prefix}{name}` | {_type(sub)} | {_cell(sub.get('description', ''))}"
                    f"{mark} |")
        rows += _rows(sub, f"{prefix}{name}.")
        items = sub.get("items")
        if isinstance(items, dict):
            rows += _rows(items, f"{prefix}{name}[].")
    return rows


def _section(name: str, schema: dict[str, Any]) -> list[str]:
    out = [f"## `twistkit {name} --json` {{#{name}}}", "", _cell(schema.get("description", "")),
           ""]
    alternatives = schema.get("oneOf") or [schema]
    for alt in alternatives:
        if len(alternatives) > 1:
            out += [f"**{alt.get('title', '')}**", ""]
        body = alt
        if alt.get("type") == "array" and isinstance(alt.get("items"), dict):
            out += ["A JSON array; each element:", ""]
            body = alt["items"]
        rows = _rows(body)
        if rows:
            out += ["| field | type | meaning |", "|---|---|---|", *rows, ""]
        elif isinstance(body.get("additionalProperties"), dict):
            extra = body["additionalProperties"]
            out += [f"An object: each key maps to a {_type(extra)} "
                    f"({_cell(extra.get('description', ''))}).", ""]
    return out


def page(schemas: Path = SCHEMAS) -> str:
    """The Markdown of the page: the convention, then one section per subcommand."""
    out = ["# JSON output", "", CONVENTION]
    out += ["| command | schema |", "|---|---|"]
    out += [f"| [`{n}`](#{n}) | `{n}.schema.json` |" for n in ORDER]
    for name in ORDER:
        schema = json.loads((schemas / f"{name}.schema.json").read_text("utf-8"))
        out += [""] + _section(name, schema)
    return "\n".join(out).rstrip() + "\n"


if __name__ == "__main__":
    sys.stdout.write(page())
