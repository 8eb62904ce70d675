"""Syntax nodes behave as the frozen, slotted dataclasses they are declared like: each class is
compared with a real dataclass made from the same source text, on every node of every domain file."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import pickle
from fractions import Fraction
from typing import Any, Union

import pytest

from dsctl.lang import syntax as S
from dsctl.lang.parse import parse_file
from dsctl.lang.syntax.base import Node, node_fields, span_field
from tests.conftest import ROOT

SYNTAX = ROOT / "dsctl" / "lang" / "syntax"


class _TwinBase:
    __slots__ = ()


def _twins() -> dict[str, type]:
    """The node classes of dsctl/lang/syntax/, declared by the same text under @dataclass."""
    scope: dict[str, Any] = {
        "Node": _TwinBase,
        "Span": S.Span,
        "node": dataclasses.dataclass(frozen=True, slots=True),
        "span_field": span_field,
        "field": dataclasses.field,
        "Fraction": Fraction,
        "Union": Union,
        "annotations": None,
    }
    for name in ("expr", "program", "theory", "files"):
        text = (SYNTAX / f"{name}.py").read_text(encoding="utf-8")
        code = "\n".join(line for line in text.splitlines() if not line.startswith(("from ", "import ")))
        exec(compile(code, f"<twin {name}>", "exec"), scope)
    return {k: v for k, v in scope.items() if isinstance(v, type) and issubclass(v, _TwinBase) and v is not _TwinBase}


TWINS = _twins()
CLASSES = sorted(
    (c for c in vars(S).values() if isinstance(c, type) and issubclass(c, Node) and c is not Node), key=str
)


def _twin(value: Any) -> Any:
    if isinstance(value, tuple):
        return tuple(_twin(v) for v in value)
    if isinstance(value, Node):
        return TWINS[type(value).__name__](**{f.name: _twin(getattr(value, f.name)) for f in node_fields(value)})
    return value


def _nodes(value: Any) -> list[Node]:
    out: list[Node] = []
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, tuple):
            stack.extend(v)
        elif isinstance(v, Node):
            out.append(v)
            stack.extend(getattr(v, f.name) for f in node_fields(v) if f.name != "span")
    return out


def test_every_node_class_has_a_twin() -> None:
    assert len(CLASSES) >= 50
    assert sorted(c.__name__ for c in CLASSES) == sorted(TWINS)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_declared_like_a_dataclass(cls: type[Node]) -> None:
    twin = TWINS[cls.__name__]
    want = [(f.name, f.default, f.compare, f.repr) for f in dataclasses.fields(twin)]
    assert [tuple(f) for f in node_fields(cls)] == want
    assert cls.__match_args__ == twin.__match_args__  # type: ignore[attr-defined]
    assert cls.__slots__ == twin.__slots__  # type: ignore[attr-defined]
    got = [(p.name, p.kind, p.default) for p in inspect.signature(cls).parameters.values()]
    assert got == [(p.name, p.kind, p.default) for p in inspect.signature(twin).parameters.values()]


def test_every_node_of_the_domains_behaves_like_its_twin() -> None:
    nodes: list[Node] = []
    for path in sorted(ROOT.glob("domains/**/*")):
        if path.suffix in (".bat", ".golog", ".map", ".trace"):
            res = parse_file(path)
            if res.tree is not None:
                nodes.extend(_nodes(res.tree))
    assert len(nodes) > 3000 and len({type(n) for n in nodes}) >= 40
    span = S.Span("elsewhere", 9, 9, 9, 10)
    for n in nodes:
        t = _twin(n)
        assert repr(n) == repr(t)
        assert hash(n) == hash(t)
        moved = type(n)(**{f.name: (span if f.name == "span" else getattr(n, f.name)) for f in node_fields(n)})
        assert moved == n and hash(moved) == hash(n)  # spans do not count
        assert pickle.loads(pickle.dumps(n)) == n and copy.deepcopy(n) == n
        assert copy.copy(n).span == n.span
        with pytest.raises(dataclasses.FrozenInstanceError):
            n.span = None
    by_class: dict[type, list[Node]] = {}
    for n in nodes:
        by_class.setdefault(type(n), []).append(n)
    for same in by_class.values():
        for a, b in zip(same[:40], same[1:41]):
            assert (a == b) == (_twin(a) == _twin(b))
            assert (a != b) == (_twin(a) != _twin(b))
    assert S.Name("x") != S.Num(1) and S.Name("x") != "x"
