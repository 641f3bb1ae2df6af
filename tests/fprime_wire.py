"""A second, test-only writer of F Prime binary sequences, from the layout in fprime-gds.

It is kept apart from the decoder on purpose: the F Prime tests check that it writes
the very bytes ``fprime-seqgen`` writes for every shipped sequence, so the hostile-input
tests can build (and corrupt) binary files here without F Prime installed.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import yaml

from rstar_exec.dictionary import Dictionary, load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.interop.fprime_seq import companion
from rstar_exec.interop.fprime_types import UNSET_F64, WireArg, wire_dictionary
from rstar_exec.sequence import Plan, check_file

ROOT = Path(__file__).resolve().parents[1]
SEQUENCES = sorted((ROOT / "sequences").glob("*.yaml"))


def value_bytes(wire: WireArg, value: Any) -> bytes:
    if value is None:
        return struct.pack(">d", UNSET_F64)
    if wire.fprime == "string":
        raw = value.encode("utf-8")
        return struct.pack(">H", len(raw)) + raw
    if wire.fprime == "bool":
        return b"\xff" if value else b"\x00"
    if wire.enum is not None:
        return struct.pack(">B", wire.enum.members.index(value))
    fmt = {"F64": ">d", "U8": ">B", "U16": ">H", "U32": ">I", "I32": ">i", "I64": ">q"}
    return struct.pack(fmt[wire.fprime], value)


def record(opcode: int, args: bytes, descriptor: int = 1, secs: int = 0, usecs: int = 0) -> bytes:
    packet = struct.pack(">HI", 0, opcode) + args
    return struct.pack(">BIII", descriptor, secs, usecs, len(packet)) + packet


def frame(records: list[bytes], count: int | None = None) -> bytes:
    """Header + records + CRC, as SeqBinaryWriter.write lays them out."""
    body = b"".join(records)
    n = len(records) if count is None else count
    head = struct.pack(">IIHB", len(body) + 4, n, 0xFFFF, 0xFF) + body
    return head + struct.pack(">I", zlib.crc32(head) & 0xFFFFFFFF)


def recrc(data: bytes) -> bytes:
    """Return ``data`` with its CRC recomputed (to reach the checks behind the CRC)."""
    head = data[:-4]
    return head + struct.pack(">I", zlib.crc32(head) & 0xFFFFFFFF)


def plan_records(plan: Plan, dictionary: Dictionary) -> list[bytes]:
    wd = wire_dictionary(dictionary)
    return [
        record(c.opcode, b"".join(value_bytes(w, c.args.get(w.name)) for w in wd.args[c.name]))
        for c in plan.commands
    ]


def shipped_plan(path: Path) -> Plan:
    result = check_file(path, load_dictionary(), load_graph())
    assert result.plan is not None, result.diagnostics
    return result.plan


def write_bin(plan: Plan, target: Path, *, with_companion: bool = True) -> Path:
    """Write ``plan`` as ``target`` (.bin) and, optionally, its companion."""
    target.write_bytes(frame(plan_records(plan, load_dictionary())))
    if with_companion:
        side = target.with_name(target.name + ".yaml")
        side.write_text(yaml.safe_dump(companion(plan), sort_keys=False), encoding="utf-8")
    return target
