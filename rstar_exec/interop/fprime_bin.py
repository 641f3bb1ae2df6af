"""Decode F Prime's binary command sequence (what ``fprime-seqgen`` writes) with our dictionary.

The layout, read from fprime-gds 4.4.1's ``SeqBinaryWriter`` (big-endian throughout)::

    header   U32 size of what follows the header (records + CRC), U32 record count,
             U16 time base, U8 time context                                  (11 bytes)
    record   U8 descriptor (0 absolute, 1 relative), U32 seconds, U32 microseconds,
             U32 length of the command packet, then the packet:
             U16 packet descriptor (0 = command), U32 opcode, the arguments in order
    CRC      U32 CRC-32 (zlib's) of every byte before it

Every length is checked against the bytes that are really there before anything is
read, so a huge length is an error, never an allocation; the file itself is read up to
a cap. Problems are reported with the record number and the byte offset: a
:class:`~rstar_exec.diagnostics.Diagnostic` treats the file as one line of bytes (line
1, column = byte offset + 1) and its message names the record and the byte.
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.filedoor import FileDoorError, read_regular
from rstar_exec.interop.fprime_types import (
    BOOL_FALSE,
    BOOL_TRUE,
    CRC_SIZE,
    DESCRIPTOR_ABSOLUTE,
    DESCRIPTOR_RELATIVE,
    FW_PACKET_COMMAND,
    HEADER_FORMAT,
    HEADER_SIZE,
    PACKET_HEAD_FORMAT,
    PACKET_HEAD_SIZE,
    RECORD_HEAD_FORMAT,
    RECORD_HEAD_SIZE,
    STRING_LENGTH_FORMAT,
    STRUCT_OF,
    UNSET_F64,
    WireArg,
    WireDictionary,
)

MAX_FILE_BYTES = 4 * 1024 * 1024  # the YAML door's cap: a sequence is small


@dataclass(frozen=True, slots=True)
class Record:
    """One decoded command record.

    Attributes:
        number: 1-based record number; ``offset`` its first byte in the file.
        descriptor, seconds, useconds: the time tag as written.
        opcode, name: the command; ``args`` its values by argument name (an absent
            optional argument is left out); ``arg_offsets`` where each value starts.
    """

    number: int
    offset: int
    descriptor: int
    seconds: int
    useconds: int
    opcode: int
    name: str
    args: dict[str, Any]
    arg_offsets: dict[str, int]


class _Refused(Exception):
    """A structural problem after which nothing further can be decoded."""

    def __init__(self, diagnostic: Diagnostic) -> None:
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic


def _diag(path: str, record: int, offset: int, rule: str, message: str) -> Diagnostic:
    where = "header" if record == 0 else f"record {record}"
    return Diagnostic(path, 1, offset + 1, rule, f"{where} at byte {offset}: {message}")


def read_capped(
    path: str | Path, cap: int = MAX_FILE_BYTES
) -> tuple[bytes | None, Diagnostic | None]:
    """Read a whole file, never more than ``cap`` bytes; a problem is a diagnostic."""
    name = str(path)
    try:
        # The one file door: regular files only, non-blocking (a FIFO never hangs).
        raw = read_regular(path, cap)
    except FileDoorError as exc:
        rule = "fprime-too-large" if exc.reason == "too-large" else "file-unreadable"
        return None, Diagnostic(name, 1, 1, rule, exc.message)
    return raw, None


def _cut_at(data: bytes, end: int) -> tuple[int, int]:
    """Return (record number, its offset) of the record a file of ``end`` bytes cuts into."""
    pos, number = HEADER_SIZE, 1
    while pos + RECORD_HEAD_SIZE <= end:
        length = struct.unpack_from(">I", data, pos + RECORD_HEAD_SIZE - 4)[0]
        nxt = pos + RECORD_HEAD_SIZE + length
        if nxt > end:
            break
        pos, number = nxt, number + 1
    return number, pos


def _check_frame(path: str, data: bytes, max_records: int) -> int:
    """Check size, CRC and record count; return the record count."""
    if not data:
        raise _Refused(
            Diagnostic(path, 1, 1, "fprime-empty", "empty file: not an F Prime sequence")
        )
    if len(data) < HEADER_SIZE + CRC_SIZE:
        raise _Refused(
            _diag(
                path,
                0,
                0,
                "fprime-truncated",
                f"{len(data)} bytes: shorter than the {HEADER_SIZE}-byte header and the "
                f"{CRC_SIZE}-byte CRC",
            )
        )
    count: int  # struct returns Any; HEADER_FORMAT's second field is a U32
    size, count, _base, _context = struct.unpack_from(HEADER_FORMAT, data, 0)
    present = len(data) - HEADER_SIZE
    if size != present:
        if present < size <= MAX_FILE_BYTES:
            number, offset = _cut_at(data, len(data))
            raise _Refused(
                _diag(
                    path,
                    number,
                    offset,
                    "fprime-truncated",
                    f"file truncated: the header says {size:,} bytes follow it, {present:,} do",
                )
            )
        raise _Refused(
            _diag(
                path,
                0,
                0,
                "fprime-size",
                f"the header says {size:,} bytes follow it, {present:,} do "
                f"(bytes appended, or not an F Prime sequence)",
            )
        )
    stored = struct.unpack_from(">I", data, len(data) - CRC_SIZE)[0]
    actual = zlib.crc32(data[: len(data) - CRC_SIZE]) & 0xFFFFFFFF
    if stored != actual:
        raise _Refused(
            Diagnostic(
                path,
                1,
                len(data) - CRC_SIZE + 1,
                "fprime-crc",
                f"CRC at byte {len(data) - CRC_SIZE}: stored {stored:#010x}, the content "
                f"gives {actual:#010x} (the file is corrupt)",
            )
        )
    if count == 0:
        raise _Refused(_diag(path, 0, 4, "fprime-record", "the sequence has no records"))
    limit = min(max_records, (present - CRC_SIZE) // (RECORD_HEAD_SIZE + PACKET_HEAD_SIZE))
    if count > limit:
        raise _Refused(
            _diag(
                path,
                0,
                4,
                "fprime-too-many-records",
                f"{count:,} records claimed; at most {limit:,} fit in the file and the "
                f"dictionary's cap is {max_records:,}",
            )
        )
    return count


def _value(
    path: str, number: int, data: bytes, pos: int, end: int, wire: WireArg
) -> tuple[Any, int]:
    """Decode one argument from data[pos:end]; return (value, next position)."""
    arg = wire.arg

    def need(n: int, what: str) -> None:
        if pos + n > end:
            raise _Refused(
                _diag(
                    path,
                    number,
                    pos,
                    "fprime-argument-size",
                    f"argument '{arg.name}' needs {n} bytes ({what}), the command has "
                    f"{end - pos} left",
                )
            )

    if wire.fprime == "string":
        need(2, "string length")
        length = struct.unpack_from(STRING_LENGTH_FORMAT, data, pos)[0]
        if length > (arg.max_length or 0):
            raise _Refused(
                _diag(
                    path,
                    number,
                    pos,
                    "fprime-argument",
                    f"string '{arg.name}' of {length:,} bytes: at most {arg.max_length} allowed",
                )
            )
        need(2 + length, "string")
        raw = data[pos + 2 : pos + 2 + length]
        try:
            return raw.decode("utf-8"), pos + 2 + length
        except UnicodeDecodeError:
            raise _Refused(
                _diag(path, number, pos, "fprime-argument", f"string '{arg.name}' is not UTF-8")
            ) from None
    if wire.fprime == "bool":
        need(1, "bool")
        byte = data[pos]
        if byte not in (BOOL_TRUE, BOOL_FALSE):
            raise _Refused(
                _diag(
                    path,
                    number,
                    pos,
                    "fprime-argument",
                    f"bool '{arg.name}' is {byte:#04x}: only 0x00 and 0xff are booleans",
                )
            )
        return byte == BOOL_TRUE, pos + 1
    fmt = STRUCT_OF[wire.enum.rep if wire.enum is not None else wire.fprime]
    size = struct.calcsize(fmt)
    need(size, wire.enum.rep if wire.enum is not None else wire.fprime)
    raw_value = struct.unpack_from(fmt, data, pos)[0]
    if wire.enum is not None:
        members = wire.enum.members
        if raw_value >= len(members):
            raise _Refused(
                _diag(
                    path,
                    number,
                    pos,
                    "fprime-argument",
                    f"enum '{arg.name}' value {raw_value} is not a member "
                    f"(0..{len(members) - 1}: {', '.join(members)})",
                )
            )
        return members[raw_value], pos + size
    if isinstance(raw_value, float) and not math.isfinite(raw_value):
        raise _Refused(
            _diag(path, number, pos, "fprime-argument", f"'{arg.name}' is {raw_value}: not finite")
        )
    return raw_value, pos + size


def _record(
    path: str,
    data: bytes,
    pos: int,
    end_of_records: int,
    number: int,
    wd: WireDictionary,
    by_opcode: dict[int, str],
) -> tuple[Record, int]:
    if pos + RECORD_HEAD_SIZE > end_of_records:
        raise _Refused(
            _diag(
                path,
                number,
                pos,
                "fprime-truncated",
                f"record header needs {RECORD_HEAD_SIZE} bytes, {end_of_records - pos} left "
                f"before the CRC (fewer records than the header's count)",
            )
        )
    descriptor, seconds, useconds, length = struct.unpack_from(RECORD_HEAD_FORMAT, data, pos)
    body = pos + RECORD_HEAD_SIZE
    if descriptor not in (DESCRIPTOR_ABSOLUTE, DESCRIPTOR_RELATIVE):
        raise _Refused(
            _diag(
                path,
                number,
                pos,
                "fprime-record",
                f"descriptor {descriptor}: only 0 (absolute) and 1 (relative) are commands",
            )
        )
    if length < PACKET_HEAD_SIZE or body + length > end_of_records:
        raise _Refused(
            _diag(
                path,
                number,
                pos + RECORD_HEAD_SIZE - 4,
                "fprime-record",
                f"command length {length:,}: must be {PACKET_HEAD_SIZE} to "
                f"{end_of_records - body:,} (the bytes left before the CRC)",
            )
        )
    end = body + length
    packet, opcode = struct.unpack_from(PACKET_HEAD_FORMAT, data, body)
    if packet != FW_PACKET_COMMAND:
        raise _Refused(
            _diag(
                path,
                number,
                body,
                "fprime-record",
                f"packet descriptor {packet}: not a command (0)",
            )
        )
    name = by_opcode.get(opcode)
    if name is None:
        raise _Refused(
            _diag(
                path,
                number,
                body + 2,
                "fprime-opcode",
                f"opcode {opcode:#06x} is not in the dictionary",
            )
        )
    cursor = body + PACKET_HEAD_SIZE
    args: dict[str, Any] = {}
    offsets: dict[str, int] = {}
    for wire in wd.args[name]:
        value, nxt = _value(path, number, data, cursor, end, wire)
        offsets[wire.name] = cursor
        if not (wire.unset_allowed and value == UNSET_F64):
            args[wire.name] = value
        cursor = nxt
    if cursor != end:
        raise _Refused(
            _diag(
                path,
                number,
                cursor,
                "fprime-argument-size",
                f"{name} takes {cursor - body - PACKET_HEAD_SIZE} bytes of arguments, "
                f"the record holds {length - PACKET_HEAD_SIZE}",
            )
        )
    record = Record(number, pos, descriptor, seconds, useconds, opcode, name, args, offsets)
    return record, end


def decode(
    data: bytes, path: str, dictionary: Dictionary, wd: WireDictionary
) -> tuple[tuple[Record, ...], tuple[Diagnostic, ...]]:
    """Decode a whole binary sequence; return its records, or the diagnostic refusing it."""
    by_opcode = {cmd.opcode: name for name, cmd in dictionary.commands.items()}
    try:
        count = _check_frame(path, data, dictionary.constants.max_sequence_commands)
        end_of_records = len(data) - CRC_SIZE
        records: list[Record] = []
        pos = HEADER_SIZE
        for number in range(1, count + 1):
            record, pos = _record(path, data, pos, end_of_records, number, wd, by_opcode)
            records.append(record)
        if pos != end_of_records:
            raise _Refused(
                _diag(
                    path,
                    count,
                    pos,
                    "fprime-trailing",
                    f"{end_of_records - pos:,} bytes after the last of the header's "
                    f"{count:,} records",
                )
            )
    except _Refused as refused:
        return (), (refused.diagnostic,)
    return tuple(records), ()
