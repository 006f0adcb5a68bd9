"""``xcook schema``: the JSON Schema of the YAML spec format."""

from __future__ import annotations

import argparse
import json
from typing import Any

from xcook.compiler.spec import Spec
from xcook.fileio import emit


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", metavar="FILE", help="write here instead of stdout")


# models that YAML may also write as one string (see xcook/compiler/spec.py)
STRING_FORMS = {
    "Term": "a name or ?variable",
    "TypedName": "'name - type' (or just 'name', of type object)",
    "Subtask": "a task call such as '(prepare lettuce1)'",
    "Ordering": "'t1 < t2'",
}


def spec_schema() -> dict[str, Any]:
    schema = Spec.model_json_schema(by_alias=False)
    defs = schema["$defs"]
    for name, text in STRING_FORMS.items():
        defs[name] = {"anyOf": [{"type": "string", "description": text}, defs[name]]}
    duration = defs["Action"]["properties"]["duration"]
    defs["Action"]["properties"]["duration"] = {"anyOf": [{"type": "number"}, duration],
                                                "description": duration.get("description", "")}
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "xcook spec (YAML)"
    return schema


def run(args: argparse.Namespace) -> int:
    emit(json.dumps(spec_schema(), indent=2, sort_keys=True), args.output)
    return 0
