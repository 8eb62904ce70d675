"""Core nodes (``dsctl.core.expr.core``) behave as ``dataclass(frozen=True, slots=True, eq=False)``
classes made from the same declarations would: the same ``__init__`` (positional, by keyword, the
default span), ``repr``, ``__match_args__``, identity equality, no assignment, pickling."""

from __future__ import annotations

import dataclasses
import pickle
from typing import Any, get_args

import pytest

from dsctl import core as C

CLASSES = [*get_args(C.Expr), *get_args(C.Prog)]


def reference(cls: Any) -> Any:
    """The dataclass the declaration of ``cls`` makes (every core field but the span is required)."""
    ns: dict[str, Any] = {"__annotations__": dict(cls.__annotations__)}
    if "span" in ns["__annotations__"]:
        ns["span"] = dataclasses.field(default=None, repr=False)
    ns["__annotations__"]["memo"] = "object"
    ns["memo"] = dataclasses.field(default=None, init=False, repr=False, compare=False)
    return dataclasses.dataclass(frozen=True, slots=True, eq=False)(type(cls.__name__, (), ns))


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_a_core_node_is_what_its_dataclass_would_be(cls: Any) -> None:
    ref = reference(cls)
    names = [n for n in cls.__annotations__ if n != "span"]
    values = [(f"v{i}", i) for i, _ in enumerate(names)]  # hashable, distinct, any type will do
    made: Any = cls(*values)
    twin = ref(*values)
    assert cls.__match_args__ == ref.__match_args__
    assert repr(made) == repr(twin).replace(ref.__qualname__, cls.__qualname__)
    assert made.memo is None and made.span is None
    if "span" in cls.__annotations__:
        by_keyword = cls(**dict(zip(names, values)), span="here")
        assert by_keyword.span == "here" and repr(by_keyword) == repr(made)
    with pytest.raises(TypeError):
        cls(*values, "span", "one too many")
    with pytest.raises(dataclasses.FrozenInstanceError):
        made.span = None
    with pytest.raises(dataclasses.FrozenInstanceError):
        del made.span
    assert not hasattr(made, "__dict__")
    assert made == made and made != cls(*values) and hash(made) == object.__hash__(made)
    again = pickle.loads(pickle.dumps(made))
    assert type(again) is cls and repr(again) == repr(made) and again.memo is None


def test_the_memo_is_set_through_the_frozen_node() -> None:
    atom = C.Const(3)
    assert C.free_vars(atom) == frozenset() and getattr(atom, "memo") == {"free_vars": frozenset()}  # noqa: B009
