"""How our dictionary's types look in F Prime: type descriptors, enum types, wire sizes.

One place holds the mapping so the JSON export, the text ``.seq`` writer and the binary
decoder cannot disagree. Rules (docs: "mapping table"):

- ``float`` -> ``F64`` (an F32 cannot hold 0.05 or 3.0e-3 exactly; F64 is bit for bit);
- ``int`` -> the smallest ``U8..U64`` (min >= 0) or ``I8..I64`` that holds [min, max];
- ``bool`` -> ``bool`` (one byte, 0xFF true, 0x00 false);
- ``enum`` -> an F Prime enum type ``<deployment>.<ArgName>``, members numbered 0.. in
  dictionary order, represented as ``U8`` (``U16`` past 256 members);
- ``string`` -> a sized string of ``max_length`` bytes (U16 length prefix on the wire).

An optional argument without a default (RSTAR_SET_PARAMS: "leave unchanged") has no F
Prime form, since F Prime arguments are positional and all present: it is carried as
:data:`UNSET_F64`, a float outside every argument's bounds, and decoded back to absent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rstar_exec.dictionary.model import ArgDef, Dictionary
from rstar_exec.errors import RstarError

# Wire layout of F Prime's binary sequence as fprime-gds 4.4.1's SeqBinaryWriter writes
# it with its default configuration (which the export pins as aliases, below).
HEADER_FORMAT = ">IIHB"  # file size after the header, record count, time base, context
HEADER_SIZE = 11
CRC_SIZE = 4
RECORD_HEAD_FORMAT = ">BIII"  # descriptor, seconds, microseconds, command length
RECORD_HEAD_SIZE = 13
PACKET_HEAD_FORMAT = ">HI"  # packet descriptor (FW_PACKET_COMMAND = 0), opcode
PACKET_HEAD_SIZE = 6
STRING_LENGTH_FORMAT = ">H"  # FwSizeStoreType
FW_PACKET_COMMAND = 0
DESCRIPTOR_ABSOLUTE = 0
DESCRIPTOR_RELATIVE = 1
BOOL_TRUE = 0xFF
BOOL_FALSE = 0x00

# F Prime aliases the export states, so a GDS reading our dictionary serialises with
# exactly the sizes the decoder above expects.
ALIASES: dict[str, str] = {
    "FwOpcodeType": "U32",
    "FwSizeStoreType": "U16",
    "FwChanIdType": "U32",
    "FwEventIdType": "U32",
    "FwPacketDescriptorType": "U16",
    "FwTimeContextStoreType": "U8",
}

UNSET_F64 = -1.0e300  # "argument not given": below every bound a dictionary may hold (1e12)

_INT_WIDTHS = (8, 16, 32, 64)
STRUCT_OF: dict[str, str] = {
    "U8": ">B",
    "U16": ">H",
    "U32": ">I",
    "U64": ">Q",
    "I8": ">b",
    "I16": ">h",
    "I32": ">i",
    "I64": ">q",
    "F32": ">f",
    "F64": ">d",
}


def primitive(name: str) -> dict[str, Any]:
    """Return the F Prime JSON type descriptor of a primitive (``U8``, ``F64``, ``bool``)."""
    if name == "bool":
        return {"name": "bool", "kind": "bool", "size": 8}
    if name.startswith("F"):
        return {"name": name, "kind": "float", "size": int(name[1:])}
    return {"name": name, "kind": "integer", "size": int(name[1:]), "signed": name[0] == "I"}


def int_type(lo: float, hi: float) -> str:
    """Return the smallest F Prime integer type holding every value of [lo, hi]."""
    signed = lo < 0
    for bits in _INT_WIDTHS:
        if signed:
            fits = -(2 ** (bits - 1)) <= lo and hi <= 2 ** (bits - 1) - 1
        else:
            fits = hi <= 2**bits - 1
        if fits:
            return f"{'I' if signed else 'U'}{bits}"
    return "I64"  # pragma: no cover - the dictionary bounds every number to 1e12


def _camel(name: str) -> str:
    return "".join(part[:1].upper() + part[1:] for part in name.split("_"))


@dataclass(frozen=True, slots=True)
class EnumType:
    """One F Prime enum type: qualified name, members in order, representation type."""

    qualified_name: str
    members: tuple[str, ...]

    @property
    def rep(self) -> str:
        """Return the integer type of the wire form."""
        return "U8" if len(self.members) <= 256 else "U16"


@dataclass(frozen=True, slots=True)
class WireArg:
    """One command argument as F Prime carries it."""

    name: str
    fprime: str  # a primitive name, "string" or an enum's qualified name
    arg: ArgDef
    enum: EnumType | None = None
    unset_allowed: bool = False  # optional without default: UNSET_F64 stands for absent

    def descriptor(self) -> dict[str, Any]:
        """Return the JSON type descriptor of this argument."""
        if self.enum is not None:
            return {"name": self.enum.qualified_name, "kind": "qualifiedIdentifier"}
        if self.fprime == "string":
            return {"name": "string", "kind": "string", "size": self.arg.max_length}
        return primitive(self.fprime)


@dataclass(frozen=True, slots=True)
class WireDictionary:
    """Our dictionary seen through F Prime: deployment, component and every command's args."""

    deployment: str
    component: str
    enums: tuple[EnumType, ...]
    args: dict[str, tuple[WireArg, ...]]  # by mnemonic, in dictionary order
    channel_enums: dict[str, EnumType]

    def qualified(self, mnemonic: str) -> str:
        """Return the F Prime name of a command, event or channel: ``deployment.component.X``."""
        return f"{self.deployment}.{self.component}.{mnemonic}"


class _EnumRegistry:
    """Names enum types after their argument; one type per distinct member list."""

    def __init__(self, deployment: str) -> None:
        self.deployment = deployment
        self.by_members: dict[tuple[str, ...], EnumType] = {}
        self.names: set[str] = set()

    def get(self, arg_name: str, owner: str, members: tuple[str, ...]) -> EnumType:
        found = self.by_members.get(members)
        if found is not None:
            return found
        name = f"{self.deployment}.{_camel(arg_name)}"
        if name in self.names:  # same argument name, other members: say whose it is
            name = f"{name}_{owner}"
        enum = EnumType(name, members)
        self.by_members[members] = enum
        self.names.add(name)
        return enum


class Unexpressible(RstarError, ValueError):
    """A dictionary entry F Prime's types cannot carry (the message says which and why)."""


def wire_dictionary(dictionary: Dictionary, component: str = "executive") -> WireDictionary:
    """Map every command argument and enum channel of ``dictionary`` to F Prime types.

    Raises:
        Unexpressible: an optional argument without a default that is not a float (only
            floats have an out-of-range sentinel that F Prime's text sequences can write).
    """
    registry = _EnumRegistry(dictionary.name)
    args: dict[str, tuple[WireArg, ...]] = {}
    for name, cmd in dictionary.commands.items():
        wires: list[WireArg] = []
        for arg in cmd.args.values():
            unset = not arg.required and arg.default is None
            if unset and arg.type != "float":
                raise Unexpressible(
                    f"{name}.{arg.name}: an optional {arg.type} argument without a default "
                    f"has no F Prime form (give it a default)"
                )
            if arg.type == "float":
                wires.append(WireArg(arg.name, "F64", arg, unset_allowed=unset))
            elif arg.type == "int":
                assert arg.min is not None and arg.max is not None  # ArgDef requires both
                wires.append(WireArg(arg.name, int_type(arg.min, arg.max), arg))
            elif arg.type == "bool":
                wires.append(WireArg(arg.name, "bool", arg))
            elif arg.type == "string":
                wires.append(WireArg(arg.name, "string", arg))
            else:
                enum = registry.get(arg.name, name, arg.values)
                wires.append(WireArg(arg.name, enum.qualified_name, arg, enum=enum))
        args[name] = tuple(wires)
    channel_enums = {
        ch.name: registry.get(ch.name, ch.name, ch.values)
        for ch in dictionary.telemetry.values()
        if ch.type == "enum"
    }
    return WireDictionary(
        deployment=dictionary.name,
        component=component,
        enums=tuple(registry.by_members.values()),
        args=args,
        channel_enums=channel_enums,
    )
