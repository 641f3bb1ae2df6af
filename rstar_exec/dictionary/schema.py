"""JSON Schemas of the dictionary format and of a dictionary's sequence format.

The sequence schema is generated from the same per-command models the checker uses,
so an editor (VS Code's YAML extension, say) flags an unknown command, a missing
argument or a value out of range while the sequence is typed. It cannot see the
feasibility or budget rules: ``rstar validate`` remains the judge.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, create_model

from rstar_exec.dictionary.model import Dictionary

SCHEMA_DRAFT = "https://json-schema.org/draft/2020-12/schema"


def dictionary_schema() -> dict[str, Any]:
    """Return the JSON Schema of a dictionary file."""
    schema = Dictionary.model_json_schema(mode="validation")
    return {"$schema": SCHEMA_DRAFT, "$id": "rstar-exec/dictionary.schema.json", **schema}


def sequence_schema(dictionary: Dictionary) -> dict[str, Any]:
    """Return the JSON Schema of a sequence file written against ``dictionary``."""
    # Imported here: the sequence layer depends on the dictionary, not the reverse.
    from rstar_exec.sequence.commands import models_for
    from rstar_exec.sequence.model import SequenceHeader

    models = tuple(models_for(dictionary).by_name.values())
    item: Any = (
        models[0] if len(models) == 1 else Annotated[_union(models), Field(discriminator="cmd")]
    )
    cap = dictionary.constants.max_sequence_commands
    model = create_model(
        "SequenceFile",
        __base__=SequenceHeader,
        commands=(list[item], Field(min_length=1, max_length=cap)),
    )  # type: ignore[valid-type]
    schema = model.model_json_schema(mode="validation")
    schema["title"] = f"rstar-exec sequence for dictionary {dictionary.name} v{dictionary.version}"
    return {
        "$schema": SCHEMA_DRAFT,
        "$id": f"rstar-exec/sequence.{dictionary.name}-v{dictionary.version}.schema.json",
        **schema,
    }


def _union(models: tuple[Any, ...]) -> Any:
    from typing import Union

    return Union[models]  # noqa: UP007 - built at run time from the dictionary
