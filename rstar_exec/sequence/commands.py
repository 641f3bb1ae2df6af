"""Per-command pydantic models generated from a dictionary, joined in a tagged union.

Each dictionary command becomes a frozen, strict model ``{cmd: Literal[NAME], args:
<NAME>Args, ack_hazard?}``; the union is discriminated on ``cmd`` so pydantic checks an
entry against exactly one model and names the bad tag. Argument fields carry the
dictionary's bounds (finite floats, ``ge``/``le``), enums become ``Literal`` values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, create_model

from rstar_exec.dictionary.model import ArgDef, Dictionary

ACK_FIELD = "ack_hazard"
ACK_MIN_CHARS = 8  # "ok" is not a reason; say why it is safe on this sol

_CONFIG = ConfigDict(extra="forbid", frozen=True, strict=True)


def _field_type(arg: ArgDef) -> Any:
    if arg.type == "float":
        return Annotated[float, Field(ge=arg.min, le=arg.max, allow_inf_nan=False)]
    if arg.type == "int":
        assert arg.min is not None and arg.max is not None  # ArgDef requires both bounds
        return Annotated[int, Field(ge=int(arg.min), le=int(arg.max))]
    if arg.type == "bool":
        return bool
    if arg.type == "enum":
        return Literal[arg.values]
    return Annotated[str, Field(max_length=arg.max_length)]


def _py_name(arg_name: str) -> str:
    # 'lambda' is a Python keyword: every field gets a safe name and the real one as alias.
    return f"a_{arg_name}"


def _args_model(cmd_name: str, args: dict[str, ArgDef]) -> type[BaseModel]:
    fields: dict[str, Any] = {}
    for name, arg in args.items():
        default = ... if arg.required else arg.default
        units = f" [{arg.units}]" if arg.units else ""
        fields[_py_name(name)] = (
            _field_type(arg),
            Field(default, alias=name, description=(arg.description or arg.describe()) + units),
        )
    config = ConfigDict(extra="forbid", frozen=True, strict=True, populate_by_name=False)
    return create_model(f"{cmd_name}_Args", __config__=config, **fields)


@dataclass(frozen=True, slots=True)
class CommandModels:
    """The generated models of one dictionary and adapters for one entry and for a list."""

    by_name: dict[str, type[BaseModel]]
    args_by_name: dict[str, type[BaseModel]]
    item_adapter: TypeAdapter[Any]
    list_adapter: TypeAdapter[Any]


def build_models(dictionary: Dictionary) -> CommandModels:
    """Generate the per-command models and the discriminated-union list adapter."""
    by_name: dict[str, type[BaseModel]] = {}
    args_by_name: dict[str, type[BaseModel]] = {}
    for name, cmd in dictionary.commands.items():
        args_model = _args_model(name, cmd.args)
        args_by_name[name] = args_model
        required = any(a.required for a in cmd.args.values())
        fields: dict[str, Any] = {
            "cmd": (Literal[name], ...),
            "args": (args_model, ... if required else Field(default_factory=args_model)),
        }
        if cmd.hazardous:
            fields[ACK_FIELD] = (
                Annotated[str, Field(min_length=ACK_MIN_CHARS, max_length=500)] | None,
                None,
            )
        by_name[name] = create_model(
            name, __config__=_CONFIG, __doc__=cmd.description or None, **fields
        )
    models = tuple(by_name.values())
    # Types built at run time: values to pydantic, not annotations mypy could check.
    union: Any = Union[models] if len(models) > 1 else models[0]  # noqa: UP007
    item: Any = Annotated[union, Field(discriminator="cmd")]
    return CommandModels(by_name, args_by_name, TypeAdapter(item), TypeAdapter(list[item]))


_CACHE: dict[str, CommandModels] = {}


def models_for(dictionary: Dictionary) -> CommandModels:
    """Return the models of ``dictionary``, built once per content hash."""
    key = dictionary.sha256  # content, so an edited copy never reuses stale models
    models = _CACHE.get(key)
    if models is None:
        models = build_models(dictionary)
        if len(_CACHE) > 16:  # a tool loading many dictionaries must not grow without end
            _CACHE.clear()
        _CACHE[key] = models
    return models


def args_of(instance: BaseModel) -> dict[str, Any]:
    """Return a validated command's arguments by their dictionary names, defaults filled."""
    # Every generated command model has an ``args`` field; BaseModel itself does not.
    args: BaseModel = instance.args  # type: ignore[attr-defined]
    return args.model_dump(by_alias=True)
