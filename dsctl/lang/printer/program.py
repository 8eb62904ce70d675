"""Programs back to text: inline when they fit in a line, else one statement a line, indented."""

from __future__ import annotations

from typing import assert_never

from .. import syntax as S
from .expr import INDENT, LEVEL_IFF, WIDTH, arg_list, format_expr, sub_expr, var_list

# Program levels: choice, sequence, statement (star, pi), primary.
_P_CHOICE, _P_SEQ, _P_STMT, _P_PRIMARY = range(4)


def _prog_level(p: S.Program) -> int:
    if isinstance(p, S.Choice):
        return _P_CHOICE
    if isinstance(p, S.Seq):
        return _P_SEQ
    if isinstance(p, (S.Star, S.Pi)):
        return _P_STMT
    return _P_PRIMARY


def _paren_block(p: S.Program, ind: str) -> str:
    """``(`` the program as a block on its own lines ``)``."""
    inner = ind + INDENT
    return "(\n" + inner + block(p, inner) + "\n" + ind + ")"


def block(p: S.Program, ind: str) -> str:
    """A program where a statement list may stand (a body, a branch, a whole program): one
    statement a line. Lines after the first start with ``ind``; the first is placed by the caller."""
    if isinstance(p, S.Seq):
        return f";\n{ind}".join(sub_program(q, _P_STMT, ind) for q in p.parts)
    if isinstance(p, S.Choice):
        inline = _prog_inline(p, ind)
        if inline is not None:
            return inline
        inner = ind + INDENT
        alts = [block(q, inner) for q in p.parts]
        return "(\n" + inner + f"\n{ind}|\n{inner}".join(alts) + "\n" + ind + ")"
    return sub_program(p, _P_CHOICE, ind)


def sub_program(p: S.Program, ctx: int, ind: str) -> str:
    """``p`` printed in a position that requires program level ``ctx``; lines after the first
    start with ``ind``."""
    if _prog_level(p) < ctx:
        inline = _prog_inline(p, ind)
        if inline is not None:
            return f"({inline})"
        # a choice's block form has its own parentheses
        return block(p, ind) if isinstance(p, S.Choice) else _paren_block(p, ind)
    if isinstance(p, (S.Seq, S.Choice)):
        inline = _prog_inline(p, ind)
        return inline if inline is not None else block(p, ind)
    if isinstance(p, S.Nil):
        return "nil"
    if isinstance(p, S.Test):
        return f"?({format_expr(p.cond)})"
    if isinstance(p, S.Call):
        return f"{p.name}({arg_list(p.args)})"
    if isinstance(p, S.Star):
        return sub_program(p.body, _P_PRIMARY, ind) + "*"
    if isinstance(p, S.Pi):
        return f"π {var_list(p.vars)}. {sub_program(p.body, _P_STMT, ind)}"
    inner = ind + INDENT
    if isinstance(p, S.While):
        return f"while {sub_expr(p.cond, LEVEL_IFF)} do\n{inner}{block(p.body, inner)}\n{ind}done"
    if isinstance(p, S.If):
        out = []
        for i, (cond, body) in enumerate(p.branches):
            out.append(
                f"{'if' if i == 0 else 'elif'} {sub_expr(cond, LEVEL_IFF)} then\n{inner}{block(body, inner)}\n{ind}"
            )
        if p.otherwise is not None:
            out.append(f"else\n{inner}{block(p.otherwise, inner)}\n{ind}")
        return "".join(out) + "fi"
    assert_never(p)


def _prog_inline(p: S.Program, ind: str) -> str | None:
    """A sequence or choice on one line, if it fits and none of its parts needs more than one."""
    if isinstance(p, S.Seq):
        parts = [sub_program(q, _P_STMT, ind) for q in p.parts]
        sep = "; "
    elif isinstance(p, S.Choice):
        parts = [sub_program(q, _P_SEQ, ind) for q in p.parts]
        sep = " | "
    else:
        text = sub_program(p, _P_CHOICE, ind)
        return None if "\n" in text else text
    text = sep.join(parts)
    if "\n" in text or len(ind) + len(text) > WIDTH:
        return None
    return text


def format_program(p: S.Program, indent: int = 0) -> str:
    """A program laid out one statement a line, with while and if bodies indented on their own lines.
    Every line starts with ``indent`` spaces."""
    ind = " " * indent
    return ind + block(p, ind)
