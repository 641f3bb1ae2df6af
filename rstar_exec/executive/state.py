"""The on-board state store: learned lower bounds and the resume checkpoint, kept like NVM.

The file is a versioned JSON envelope ``{"format", "version", "sha256", "payload"}``;
``sha256`` is over the canonical JSON of ``payload``. Writes are atomic (temporary file in
the same directory, flush, fsync, ``os.replace``, fsync of the directory), so a kill at
any instant leaves either the old file or the new one. A corrupt, foreign or other-
dictionary file is *refused* (a value, never an exception reaching the user): the
executive emits ``STATE_REFUSED`` and cold-starts, as cFE treats a failed Critical Data
Store check like a power-on reset; the refused file is moved aside, whole, to a unique
``.refused`` / ``.refused.N`` name (:func:`keep_refused`: a rename, so its bytes, owner
and mode are kept and nothing is read or copied).

The path is read through :func:`rstar_exec.filedoor.read_regular` without following a
symlink and never more than :data:`MAX_STATE_BYTES`; a symlink, FIFO, device or
directory there is ``unusable``: the run is refused (nothing is renamed or written).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from rstar_exec.atomicfile import write_atomic
from rstar_exec.errors import StateError
from rstar_exec.filedoor import FileDoorError, create_exclusive, read_regular

FORMAT = "rstar-exec/onboard-state"
VERSION = 1
# A real envelope is a few kB (a 121-command surrogate sol: 2.1 kB); with every field at
# its cap below (10,000 switches, 256 settings, the longest names) it encodes to 1.3 MB.
# The cap bounds every read, with room for a PyBullet snapshot; a write past it is refused.
MAX_STATE_BYTES = 4 * 1024 * 1024
MAX_SWITCHES = 10_000
MAX_ATTEMPTS = 10_000  # resumes of one sol; far beyond any real count of restarts
MAX_SOLS = 10**9

Finite = Annotated[float, Field(ge=-1e12, le=1e12, allow_inf_nan=False)]
PositiveCost = Annotated[float, Field(gt=0.0, le=1e9, allow_inf_nan=False)]
Count = Annotated[int, Field(ge=0, le=10**12)]
Hex64 = Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")]
ModeName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Z][A-Z0-9_]*$")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class DictionaryPin(_Strict):
    """Which dictionary the learned values belong to."""

    name: str = Field(min_length=1, max_length=64)
    version: Count
    sha256: Hex64


class Params(_Strict):
    """R* parameters in force (eq. 11, 10, 15, 19)."""

    alpha: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)]
    delta: Annotated[float, Field(gt=0.0, le=1e6, allow_inf_nan=False)]
    lam: Annotated[float, Field(gt=0.0, le=1e6, allow_inf_nan=False)]
    rho: Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)]


class ModeTotals(_Strict):
    """Distance, energy and unit steps in one mode."""

    distance_m: Finite = 0.0
    energy_j: Finite = 0.0
    steps: Count = 0


class SwitchRecord(_Strict):
    """One mode switch R* made, and where."""

    cmd_index: Count
    at_m: Finite
    from_mode: ModeName
    to_mode: ModeName


class Totals(_Strict):
    """What the sol has done so far."""

    distance_m: Finite = 0.0
    energy_j: Finite = 0.0
    time_s: Finite = 0.0
    mode_switches: Count = 0
    steps: Count = 0
    by_mode: dict[ModeName, ModeTotals] = Field(default_factory=dict, max_length=64)
    switches: tuple[SwitchRecord, ...] = Field(default=(), max_length=MAX_SWITCHES)


class Counters(_Strict):
    """F Prime / cFS-style command counters."""

    executed: Count = 0
    failed: Count = 0


class PlantPose(_Strict):
    """What of the plant must persist across a restart."""

    posture: ModeName
    position_m: Finite = 0.0
    time_s: Finite = 0.0


class SelectorRecord(_Strict):
    """The mode selector a SELECTOR_SET put in force, and its model product."""

    selector: Literal["RSTAR", "LEARNED", "GUARDED"]
    product: str = Field(default="", max_length=255)
    sha256: str = Field(default="", pattern=r"^([0-9a-f]{64})?$")


CheckpointStatus = Literal["running", "completed", "faulted", "halted"]


class Checkpoint(_Strict):
    """Progress of the sol in flight, written after every completed command."""

    sequence_sha256: Hex64
    sequence_name: str = Field(max_length=200)
    sol: Count
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)]
    scenario: str = Field(max_length=500)
    plant: str = Field(max_length=64)
    out_dir: str = Field(max_length=4096)
    next_index: Count
    counters: Counters
    totals: Totals
    pose: PlantPose
    mode: ModeName | None = None
    params: Params
    settings: dict[
        Annotated[str, Field(max_length=64)],
        bool | Annotated[float, Field(allow_inf_nan=False)] | str,
    ] = Field(default_factory=dict, max_length=256)
    plant_snapshot: dict[str, Any] | None = None
    selector: SelectorRecord | None = None  # None: R*, the default (older states)
    stop_reason: str = Field(default="", max_length=2000)
    event_seq: Count
    attempt: Annotated[int, Field(ge=0, le=MAX_ATTEMPTS)] = 0
    run_id: str = Field(default="", max_length=32, pattern=r"^[0-9a-f]*$")
    status: CheckpointStatus = "running"


class Payload(_Strict):
    """Everything the on-board state holds."""

    dictionary: DictionaryPin
    lower_bounds: dict[ModeName, PositiveCost] = Field(max_length=64)
    params: Params
    sols_completed: Annotated[int, Field(ge=0, le=MAX_SOLS)] = 0
    checkpoint: Checkpoint | None = None


@dataclass(frozen=True, slots=True)
class Loaded:
    """A state file that was accepted."""

    payload: Payload


@dataclass(frozen=True, slots=True)
class Refused:
    """A state file that was refused, and why (``reason`` is a stable code)."""

    reason: Literal[
        "unusable",
        "unreadable",
        "too-large",
        "not-json",
        "bad-envelope",
        "bad-checksum",
        "bad-version",
        "bad-payload",
        "foreign-dictionary",
        "implausible",
    ]
    message: str

    @property
    def usable(self) -> bool:
        """Whether the path holds a regular file that can be moved aside (else: refuse the run)."""
        return self.reason not in ("unusable", "unreadable")


@dataclass(frozen=True, slots=True)
class Missing:
    """No state file yet: a cold start."""


LoadResult = Loaded | Refused | Missing


def canonical_json(obj: object) -> bytes:
    """Serialise ``obj`` canonically (sorted keys, no spaces, no NaN) for hashing."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def _reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name} in state file")


def decode_state(raw: bytes, dictionary_sha256: str) -> Loaded | Refused:
    """Check a state file's bytes: envelope, checksum, version, schema, dictionary pin.

    Args:
        raw: the file's bytes.
        dictionary_sha256: hash of the dictionary in use; a state for another is refused.

    Returns:
        ``Loaded`` with the payload, or ``Refused`` with a reason code and a message.
    """
    if len(raw) > MAX_STATE_BYTES:
        return Refused("too-large", f"state file is {len(raw)} bytes (cap {MAX_STATE_BYTES})")
    try:
        doc = json.loads(raw.decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        return Refused("not-json", f"state file is not valid JSON: {exc}")
    if (
        not isinstance(doc, dict)
        or set(doc) != {"format", "version", "sha256", "payload"}
        or doc.get("format") != FORMAT
    ):
        return Refused("bad-envelope", f"not an {FORMAT} envelope")
    if doc["version"] != VERSION:
        return Refused("bad-version", f"state version {doc['version']!r}, expected {VERSION}")
    try:
        digest = hashlib.sha256(canonical_json(doc["payload"])).hexdigest()
    except (TypeError, ValueError) as exc:
        return Refused("bad-payload", f"payload cannot be hashed: {exc}")
    if digest != doc["sha256"]:
        return Refused("bad-checksum", "state checksum does not match its payload (corrupt)")
    try:
        payload = Payload.model_validate(doc["payload"], strict=False)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        return Refused("bad-payload", f"state payload invalid at {where}: {first['msg']}")
    if payload.dictionary.sha256 != dictionary_sha256:
        return Refused(
            "foreign-dictionary",
            f"state belongs to dictionary {payload.dictionary.name} "
            f"v{payload.dictionary.version} sha256 {payload.dictionary.sha256[:12]}…, "
            f"not the one in use ({dictionary_sha256[:12]}…)",
        )
    return Loaded(payload)


def encode_state(payload: Payload) -> bytes:
    """Wrap a payload in the versioned, checksummed envelope."""
    body = payload.model_dump(mode="json")
    envelope = {
        "format": FORMAT,
        "version": VERSION,
        "sha256": hashlib.sha256(canonical_json(body)).hexdigest(),
        "payload": body,
    }
    return json.dumps(envelope, sort_keys=True, indent=1, allow_nan=False).encode() + b"\n"


def read_state(path: Path, dictionary_sha256: str) -> LoadResult:
    """Read and check the state file at ``path`` (missing = cold start).

    The path's own symlink is not followed and only a regular file of at most
    :data:`MAX_STATE_BYTES` is read (a FIFO or a device is refused without blocking).
    """
    try:
        raw = read_regular(path, MAX_STATE_BYTES, follow_symlinks=False)
    except FileDoorError as exc:
        if exc.reason == "missing":
            return Missing()
        if exc.reason == "too-large":
            return Refused("too-large", f"state file {exc.message}")
        if exc.reason in ("symlink", "not-regular"):
            return Refused("unusable", f"state path {exc.message}")
        return Refused("unreadable", f"cannot read state file: {exc.message}")
    return decode_state(raw, dictionary_sha256)


def keep_refused(path: Path) -> Path:
    """Move a refused state file aside to the first free ``.refused[.N]`` name; return it.

    A rename: the file keeps its bytes, owner and mode (nothing is read, copied or
    widened), and a name already taken (an earlier refusal) is never overwritten.

    Raises:
        StateError: it could not be moved (the run must not then write over it).
    """
    for n in range(1000):
        aside = path.with_name(f"{path.name}.refused" + (f".{n}" if n else ""))
        try:
            fd = create_exclusive(aside, 0o600)  # claim the name; the rename replaces it
        except FileExistsError:
            continue
        except OSError as exc:
            raise StateError(f"cannot keep refused state {path}: {exc.strerror}") from None
        os.close(fd)
        try:
            os.rename(path, aside)
        except OSError as exc:
            aside.unlink(missing_ok=True)
            raise StateError(f"cannot move refused state {path} aside: {exc.strerror}") from None
        return aside
    raise StateError(f"cannot keep refused state {path}: 1000 earlier refusals beside it")


def write_state(path: Path, payload: Payload) -> None:
    """Persist ``payload`` at ``path`` atomically, keeping the mode of the file it replaces.

    Raises:
        StateError: the envelope would exceed :data:`MAX_STATE_BYTES` (it could not be
            read back), or the path is not a regular file.
        OSError: the write itself failed (disk full, ...).
    """
    data = encode_state(payload)
    if len(data) > MAX_STATE_BYTES:
        raise StateError(f"state of {len(data):,} bytes exceeds the cap of {MAX_STATE_BYTES:,}")
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        mode = None
    else:
        if not stat.S_ISREG(info.st_mode):
            raise StateError(f"state path {path} is not a regular file; not written")
        mode = stat.S_IMODE(info.st_mode)
    write_atomic(path, data, mode=mode)
