"""The JSON Schemas (draft 2020-12) of the ``--json`` output of every subcommand.

One file ``<subcommand>.schema.json`` per subcommand that has ``--json``, shipped with the
package.  They write down one convention: numbers are JSON numbers, a value that is
undefined or infinite is ``null`` (never a string such as ``"inf"``;
:func:`twistkit.cli.common.json_text`), grid coordinates are the decimal values typed, and
every field is described once, in its schema's ``description``.  :func:`load_schema` reads
one; validating against it needs the ``jsonschema`` package (the ``test`` extra).
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

__all__ = ["SCHEMA_NAMES", "load_schema", "schema_text", "fields_epilog"]

#: The subcommands with ``--json``, each with its schema.
SCHEMA_NAMES = ("simulate", "theory", "table1", "sweep", "bifurcation", "continue", "map",
                "ensemble", "basin", "design", "convergence", "benchmark", "warmup",
                "reproduce")


def schema_text(name: str) -> str:
    """The text of the schema of subcommand ``name`` (one of :data:`SCHEMA_NAMES`).

    Examples
    --------
    >>> schema_text("warmup").startswith("{")
    True
    """
    if name not in SCHEMA_NAMES:
        raise KeyError(f"no JSON schema for {name!r}; one of {', '.join(SCHEMA_NAMES)}")
    return resources.files(__name__).joinpath(f"{name}.schema.json").read_text("utf-8")


@cache
def _load(name: str) -> str:
    return schema_text(name)


def load_schema(name: str) -> dict[str, Any]:
    """The schema of subcommand ``name`` as a dict (a fresh copy on each call).

    Examples
    --------
    >>> s = load_schema("simulate")
    >>> s["$schema"], s["properties"]["max_deviation"]["type"]
    ('https://json-schema.org/draft/2020-12/schema', 'number')
    """
    return json.loads(_load(name))


def fields_epilog(name: str, fields: tuple[str, ...]) -> str:
    """The ``--help`` words that define ``fields`` of subcommand ``name``'s ``--json``:
    the descriptions of its schema, so that each field is defined in one place.

    Examples
    --------
    >>> fields_epilog("simulate", ("nsteps",))
    '--json fields: nsteps: accepted steps of the integrator.'
    """
    props = load_schema(name)["properties"]
    return "--json fields: " + " ".join(f"{f}: {props[f]['description']}." for f in fields)
