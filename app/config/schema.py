"""The JSON Schema of scenario files, from the sections' pydantic fields (for editors that
check TOML against a schema, e.g. Taplo's ``#:schema`` comment)."""

from __future__ import annotations

from typing import Any

from pydantic import TypeAdapter

from proactive.config.scenario import Scenario

SCHEMA_URI = "https://json-schema.org/draft/2020-12/schema"


def scenario_schema() -> dict[str, Any]:
    """A JSON Schema (draft 2020-12) of a scenario file: every key with its type, bounds,
    default and doc; unknown keys refused; ``[floor]`` required.  The rules across keys
    (cells on the floor, theta's length, ...) are checked by loading the file only."""
    schema = TypeAdapter(Scenario).json_schema(mode="validation")
    schema["properties"].pop("source", None)
    schema.pop("title", None)
    return {"$schema": SCHEMA_URI, "title": "proactive scenario", **schema}
