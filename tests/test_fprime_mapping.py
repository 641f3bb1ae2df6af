"""The F Prime type mapping and format conversion, on hand-computed cases (no F Prime needed)."""

from __future__ import annotations

import pytest

from rstar_exec.dictionary import load_dictionary, load_dictionary_text
from rstar_exec.dictionary.model import EventDef
from rstar_exec.interop.fprime_json import event_format, export_dictionary
from rstar_exec.interop.fprime_types import Unexpressible, int_type, wire_dictionary


@pytest.mark.parametrize(
    ("lo", "hi", "name"),
    [
        (1, 9, "U8"),
        (0, 255, "U8"),
        (0, 256, "U16"),
        (0, 65536, "U32"),
        (0, 2**32, "U64"),
        (-1, 1, "I8"),
        (-128, 127, "I8"),
        (-129, 0, "I16"),
        (-1, 40000, "I32"),
        (-(10**12), 10**12, "I64"),
    ],
)
def test_int_type_is_the_smallest_that_holds_the_range(lo: int, hi: int, name: str) -> None:
    assert int_type(lo, hi) == name


@pytest.mark.parametrize(
    ("fmt", "fpp", "params"),
    [
        (
            "mode {a} -> {b} at {d:.3f} m",
            "mode {} -> {} at {.3f} m",
            [("a", "string"), ("b", "string"), ("d", "F64")],
        ),
        ("n {k:d}", "n {d}", [("k", "I64")]),
        ("big {x:,}", "big {}", [("x", "string")]),
        ("{x} and {x}", "{} and {}", [("x", "string"), ("x_2", "string")]),
        ("{e:.2e}!", "{.2e}!", [("e", "F64")]),
    ],
)
def test_event_formats_become_fpp_placeholders(fmt: str, fpp: str, params: list) -> None:
    got, formal = event_format(EventDef(name="E", id=1, severity="DIAGNOSTIC", format=fmt))
    assert got == fpp
    assert [(n, t["name"]) for n, t in formal] == params


def test_shipped_dictionary_types() -> None:
    wd = wire_dictionary(load_dictionary())
    assert [e.qualified_name for e in wd.enums] == [
        "robosimian.Mode",
        "robosimian.Posture",
        "robosimian.Selector",
        "robosimian.Product",
    ]
    assert [(w.name, w.fprime) for w in wd.args["DOWNLINK"]] == [
        ("product", "robosimian.Product"),
        ("priority", "U8"),
        ("label", "string"),
    ]
    assert all(w.unset_allowed for w in wd.args["RSTAR_SET_PARAMS"])
    assert wd.channel_enums["mode"].qualified_name == "robosimian.Mode"
    body = export_dictionary(load_dictionary())
    traverse = next(c for c in body["commands"] if c["name"].endswith(".TRAVERSE"))
    assert traverse["opcode"] == 0x0101
    assert "range [0.01, 100] m" in traverse["formalParams"][0]["annotation"]
    reset = next(c for c in body["commands"] if c["name"].endswith(".RSTAR_RESET_BOUNDS"))
    assert "HAZARDOUS" in reset["annotation"]


def test_an_enum_name_reused_with_other_members_gets_its_owner() -> None:
    text = (
        "name: t\nversion: 1\nconstants: {xi_min_m: 0.005, no_progress_distance_m: 0.05, "
        "no_progress_time_s: 1.0, sol_energy_budget_j: 1.0, sol_duration_budget_s: 1.0, "
        "alpha: 0.1, delta: 1.0, lam: 1.0, rho: 0.5}\ncommands:\n"
        "  A: {opcode: 1, category: system, args: {mode: {type: enum, values: [X, Y]}}}\n"
        "  B: {opcode: 2, category: system, args: {mode: {type: enum, values: [Z]}}}\n"
        "  C: {opcode: 3, category: system, args: {n: {type: int, min: 0, max: 9, "
        "required: false}}}\n"
    )
    with pytest.raises(Unexpressible, match="C.n"):
        wire_dictionary(load_dictionary_text(text))
    wd = wire_dictionary(load_dictionary_text(text.split("  C:")[0]))
    assert [e.qualified_name for e in wd.enums] == ["t.Mode", "t.Mode_B"]


def _command_values(dictionary):  # noqa: ANN001, ANN202 - a Hypothesis strategy builder
    from hypothesis import strategies as st

    def values(name: str):  # noqa: ANN202
        cmd = dictionary.commands[name]
        fields = {}
        for arg in cmd.args.values():
            if arg.type == "float":
                s = st.floats(arg.min, arg.max, allow_nan=False)
                fields[arg.name] = st.none() | s if not arg.required and arg.default is None else s
            elif arg.type == "int":
                fields[arg.name] = st.integers(int(arg.min), int(arg.max))
            elif arg.type == "bool":
                fields[arg.name] = st.booleans()
            elif arg.type == "enum":
                fields[arg.name] = st.sampled_from(arg.values)
            else:
                fields[arg.name] = st.text(max_size=arg.max_length or 0).filter(
                    lambda t, n=arg.max_length: len(t.encode()) <= n
                )
        return st.tuples(st.just(name), st.fixed_dictionaries(fields))

    return st.sampled_from(sorted(dictionary.commands)).flatmap(values)


def test_any_values_decode_bit_for_bit() -> None:
    import struct

    from fprime_wire import frame, record, value_bytes
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from rstar_exec.interop.fprime_bin import decode

    d = load_dictionary()
    wd = wire_dictionary(d)

    @settings(max_examples=200)
    @given(st.lists(_command_values(d), min_size=1, max_size=5))
    def check(commands: list) -> None:
        recs = [
            record(d.commands[n].opcode, b"".join(value_bytes(w, v[w.name]) for w in wd.args[n]))
            for n, v in commands
        ]
        records, diags = decode(frame(recs), "p.bin", d, wd)
        assert diags == ()
        for rec, (name, values) in zip(records, commands, strict=True):
            assert rec.name == name
            assert rec.args.keys() == {k for k, v in values.items() if v is not None}
            for k, got in rec.args.items():
                if isinstance(got, float):
                    assert struct.pack(">d", got) == struct.pack(">d", values[k])
                else:
                    assert got == values[k] and type(got) is type(values[k])

    check()
