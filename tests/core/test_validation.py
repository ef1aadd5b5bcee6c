"""Strict reading of configuration documents: what is accepted, and the one line that names what is not."""

from __future__ import annotations

import dataclasses
import datetime
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import pytest

from adrl import validation
from adrl.errors import ConfigError
from adrl.learners.config import LearnerConfig
from adrl.validation import STRICT, _dataclass_in, _owner, _show, parse, read_yaml


@dataclass(frozen=True)
class Inner:
    a: int = 0
    b: str = "s"
    __pydantic_config__ = STRICT


@dataclass(frozen=True)
class Outer:
    x: int
    inner: Inner = Inner()
    items: tuple[Inner, ...] = ()
    ratio: float = 1.0
    flag: bool = False
    __pydantic_config__ = STRICT

    def __post_init__(self) -> None:
        if self.ratio < 0:
            raise ConfigError(f"ratio={self.ratio} is out of range; accepted is [0, inf)")
        if self.ratio > 100:
            raise ValueError(f"ratio={self.ratio} is too large")


@dataclass(frozen=True)
class Mid:
    inner: Inner = Inner()
    name: str = ""
    __pydantic_config__ = STRICT


@dataclass(frozen=True)
class Deep:
    mids: tuple[Mid, ...] = ()
    __pydantic_config__ = STRICT


@dataclass(frozen=True)
class Asserted:
    r: float = 0.0
    __pydantic_config__ = STRICT

    def __post_init__(self) -> None:
        if self.r >= 5:  # an assert here would be rewritten by pytest
            raise AssertionError(f"r={self.r} must be below 5")


class Pair(NamedTuple):
    """Not a dataclass: pydantic refuses its unknown keys as extra_forbidden."""
    x: int
    y: int = 0


class Pairs(NamedTuple):
    pair: Pair


# the same shape with real (not string) annotations, as a module without `from __future__ import annotations` has
Plain = dataclasses.make_dataclass("Plain", [("inner", Inner, dataclasses.field(default=Inner())), ("n", int, 0)],
                                   frozen=True, namespace={"__pydantic_config__": STRICT})


def said(data, cls=Outer, source="run.yaml") -> str:
    with pytest.raises(ConfigError) as err:
        parse(cls, data, source)
    return str(err.value)


def test_a_whole_nested_document_is_read_into_the_dataclasses_lists_as_tuples():
    got = parse(Outer, {"x": 3, "inner": {"a": 1}, "items": [{"b": "t"}, {}], "ratio": 2.5, "flag": True}, "f")
    assert got == Outer(3, Inner(1, "s"), (Inner(0, "t"), Inner()), 2.5, True)
    assert parse(Outer, {"x": 3}, "f") == Outer(3)
    assert parse(Outer, {"x": 3}, "f") == Outer(3), "read again (the adapter is kept)"
    assert parse(Plain, {"inner": {"a": 2}}, "f") == Plain(Inner(2))


def test_the_top_level_must_be_a_mapping():
    assert said([1, 2]) == "run.yaml: expected a mapping of keys at the top level, got [1, 2]; " \
                           "accepted keys are x, inner, items, ratio, flag"
    assert said("text", cls=Inner) == "run.yaml: expected a mapping of keys at the top level, got 'text'; " \
                                      "accepted keys are a, b"
    assert said(None).startswith("run.yaml: expected a mapping of keys at the top level, got None;")


def test_values_yaml_has_but_json_has_not_are_refused():
    assert said({"x": datetime.date(2024, 1, 1)}) == ("run.yaml: value datetime.date(2024, 1, 1) (date) is not "
                                                      "accepted; use numbers, strings, true/false, lists and mappings")
    assert said({"x": 1, "ratio": math.nan}) == "run.yaml: Out of range float values are not JSON compliant"
    assert said({"x": 1, "ratio": math.inf}) == "run.yaml: Out of range float values are not JSON compliant"


def test_strict_types_no_strings_for_numbers_no_ints_for_bools():
    assert said({"x": "5"}) == "run.yaml: x: input should be a valid integer, got '5'"
    assert said({"x": 1, "flag": 1}) == "run.yaml: flag: input should be a valid boolean, got 1"
    assert said({"x": 1, "inner": {"a": 1.5}}) == "run.yaml: inner.a: input should be a valid integer, got 1.5"
    assert said({"x": 1, "items": [{}, {"b": 7}]}) == "run.yaml: items.1.b: input should be a valid string, got 7"


def test_an_unknown_key_is_named_with_the_keys_accepted_where_it_is():
    assert said({"x": 1, "colour": "red"}) == ("run.yaml: unknown key 'colour'; accepted there are x, inner, items, "
                                               "ratio, flag")
    assert said({"x": 1, "inner": {"c": 1}}) == "run.yaml: unknown key 'inner.c'; accepted there are a, b"
    assert said({"x": 1, "items": [{}, {"c": 1}]}) == "run.yaml: unknown key 'items.1.c'; accepted there are a, b"
    assert said({"inner": {"c": 1}}, cls=Plain) == "run.yaml: unknown key 'inner.c'; accepted there are a, b"


def test_a_missing_key_is_named():
    assert said({}) == "run.yaml: x is required"


def test_range_rules_of_the_dataclasses_come_through_in_their_own_words():
    assert said({"x": 1, "ratio": -1.0}) == "run.yaml: ratio=-1.0 is out of range; accepted is [0, inf)"
    assert said({"x": 1, "ratio": 200.0}) == "run.yaml: ratio=200.0 is too large"
    assert said({"alpha": 0.0}, cls=LearnerConfig).startswith("run.yaml: alpha=0.0 is out of range; accepted is ")


def test_long_values_are_cut_in_the_message_and_odd_floats_shown_as_they_are():
    assert _show("x" * 10) == "'xxxxxxxxxx'"
    assert _show("y" * 58) == "'" + "y" * 58 + "'", "60 characters: whole"
    assert _show("y" * 59) == "'" + "y" * 56 + "...", "61: the first 57 and ..."
    assert _show(math.inf) == "inf" and _show(-math.inf) == "-inf" and _show(1.5) == "1.5"
    assert said({"x": "z" * 100}) == "run.yaml: x: input should be a valid integer, got '" + "z" * 56 + "..."


def test_the_owner_of_a_location_is_the_dataclass_holding_it():
    assert _owner(Outer, ()) is Outer
    assert _owner(Outer, ("inner",)) is Inner
    assert _owner(Outer, ("items", 3)) is Inner
    assert _owner(Outer, ("nothing",)) is Outer
    assert _owner(Outer, ("x",)) is Outer, "a plain field holds no dataclass"
    assert _owner(Plain, ("inner",)) is Inner
    assert _dataclass_in(tuple[int, Inner]) is Inner and _dataclass_in(int) is None and _dataclass_in(Inner()) is None


def test_an_unreadable_configuration_file_is_one_config_error(tmp_path: Path):
    with pytest.raises(ConfigError, match=r"^cannot read launch file .*missing\.yaml: No such file or directory$"):
        read_yaml(tmp_path / "missing.yaml", "launch file")
    (tmp_path / "ok.yaml").write_text("a: 1\n")
    assert read_yaml(tmp_path / "ok.yaml", "launch file") == {"a": 1}


def test_an_unknown_key_deep_in_a_list_of_nested_dataclasses_names_the_innermost_keys():
    assert said({"mids": [{}, {"inner": {"c": 1}}]}, cls=Deep) == ("run.yaml: unknown key 'mids.1.inner.c'; "
                                                                  "accepted there are a, b")
    assert said({"mids": [{"nick": 1}]}, cls=Deep) == "run.yaml: unknown key 'mids.0.nick'; accepted there are inner, name"


def test_a_type_that_is_no_dataclass_has_no_keys_to_list():
    assert said([1], cls=Pair) == "run.yaml: expected a mapping of keys at the top level, got [1]; accepted keys are (none)"
    assert said({"x": 1, "z": 2}, cls=Pair) == "run.yaml: unknown key 'z'; accepted there are (none)"
    assert said({"pair": {"x": 1, "z": 2}}, cls=Pairs) == "run.yaml: unknown key 'pair.z'; accepted there are (none)"
    assert parse(Pair, {"x": 1}, "f") == Pair(1, 0)


def test_an_error_of_the_whole_document_is_named_at_the_top_level():
    assert said({"a": 1}, cls=int) == "run.yaml: (top level): input should be a valid integer, got {'a': 1}"


def test_an_assertion_of_a_dataclass_comes_through_as_pydantic_words_it():
    assert said({"r": 9.0}, cls=Asserted) == "run.yaml: Assertion failed, r=9.0 must be below 5"


def test_each_class_is_compiled_to_a_validator_once(monkeypatch):
    monkeypatch.setattr(validation, "_ADAPTERS", {})
    assert parse(Inner, {"a": 1}, "f") == Inner(1)
    (adapter,) = validation._ADAPTERS.values()
    assert list(validation._ADAPTERS) == [Inner]
    assert parse(Inner, {"a": 2}, "f") == Inner(2)
    assert validation._ADAPTERS[Inner] is adapter
