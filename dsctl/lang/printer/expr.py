"""Terms and formulas back to text, parenthesised by the grammar's precedence."""

from __future__ import annotations

from collections.abc import Iterable
from typing import assert_never

from ...numbers import Rational
from .. import syntax as S

# Lines longer than this are broken where the layout allows (before ∨ in axioms, between
# alternatives of an initial belief, between the statements of a program).
WIDTH = 100
INDENT = "  "

# Precedence levels, loosest first. A subexpression is parenthesised when its level is below the
# level its position requires.
_COND, LEVEL_IFF, _IMPLIES, _OR, _AND, _UNARY, _CMP, _SUM, _PRODUCT, _FACTOR, _PRIMARY = range(11)

_CMP_SYMBOL = {"=": "=", "!=": "≠", "<": "<", "<=": "≤", ">": ">", ">=": "≥"}
_QUANT_SYMBOL = {"exists": "∃", "forall": "∀"}


def decimal_text(value: int | Rational) -> str:
    """A number as a literal the lexer reads back to the same value, where one exists."""
    if isinstance(value, int) or value.denominator == 1:
        return str(int(value))
    sign = "-" if value < 0 else ""
    num, den = abs(value.numerator), value.denominator
    twos = fives = 0
    d = den
    while d % 2 == 0:
        d //= 2
        twos += 1
    while d % 5 == 0:
        d //= 5
        fives += 1
    if d != 1:  # no finite decimal: print the quotient (it parses as a division, not a literal)
        return f"{sign}{num}/{den}"
    digits = max(twos, fives)
    scaled = num * 10**digits // den
    whole, frac = divmod(scaled, 10**digits)
    return f"{sign}{whole}.{frac:0{digits}d}"


def _num_text(n: S.Num) -> str:
    return n.text if n.text else decimal_text(n.value)


def _level(e: S.Expr) -> int:
    if isinstance(e, S.Cond):
        return _COND
    if isinstance(e, S.Iff):
        return LEVEL_IFF
    if isinstance(e, S.Implies):
        return _IMPLIES
    if isinstance(e, S.Or):
        return _OR
    if isinstance(e, S.And):
        return _AND
    if isinstance(e, (S.Not, S.Quant)):
        return _UNARY
    if isinstance(e, S.Compare):
        return _CMP
    if isinstance(e, S.BinOp):
        return _SUM if e.op in ("+", "-") else _PRODUCT
    if isinstance(e, S.Neg):
        return _FACTOR
    if isinstance(e, S.Num):
        text = _num_text(e)
        if "/" in text:  # a fraction with no decimal form prints as a division
            return _PRODUCT
        return _FACTOR if text.startswith("-") else _PRIMARY
    return _PRIMARY


def var_list(vs: Iterable[S.VarDecl]) -> str:
    return ", ".join(v.name if v.sort is None else f"{v.name}: {v.sort}" for v in vs)


def arg_list(args: Iterable[S.Expr]) -> str:
    return ", ".join(sub_expr(a, _COND) for a in args)


def sub_expr(e: S.Expr, ctx: int) -> str:
    """``e`` printed in a position that requires precedence level ``ctx``."""
    text = _expr_bare(e)
    return f"({text})" if _level(e) < ctx else text


def _expr_bare(e: S.Expr) -> str:
    if isinstance(e, S.Name):
        return e.id
    if isinstance(e, S.Num):
        return _num_text(e)
    if isinstance(e, S.Bool):
        return "true" if e.value else "false"
    if isinstance(e, S.App):
        return f"{e.name}({arg_list(e.args)})"
    if isinstance(e, S.Neg):
        return "-" + sub_expr(e.arg, _FACTOR)
    if isinstance(e, S.BinOp):
        level = _SUM if e.op in ("+", "-") else _PRODUCT
        return f"{sub_expr(e.left, level)} {e.op} {sub_expr(e.right, level + 1)}"
    if isinstance(e, S.Compare):
        return f"{sub_expr(e.left, _SUM)} {_CMP_SYMBOL.get(e.op, e.op)} {sub_expr(e.right, _SUM)}"
    if isinstance(e, S.Not):
        return "¬" + sub_expr(e.arg, _UNARY)
    if isinstance(e, S.And):
        return " ∧ ".join(sub_expr(p, _UNARY) for p in e.parts)
    if isinstance(e, S.Or):
        return " ∨ ".join(sub_expr(p, _AND) for p in e.parts)
    if isinstance(e, S.Implies):
        return f"{sub_expr(e.left, _OR)} ⊃ {sub_expr(e.right, _IMPLIES)}"
    if isinstance(e, S.Iff):
        return f"{sub_expr(e.left, LEVEL_IFF)} ≡ {sub_expr(e.right, _IMPLIES)}"
    if isinstance(e, S.Quant):
        # Always parenthesised: a quantifier binds only the next unit.
        return f"{_QUANT_SYMBOL[e.kind]}{var_list(e.vars)} ({sub_expr(e.body, _COND)})"
    if isinstance(e, S.Cond):
        # Nested conditionals in condition and then positions are parenthesised for the reader;
        # the grammar would take them bare too. The else branch extends to the right as far as it can.
        out = []
        for i, (cond, then) in enumerate(e.branches):
            out.append(f"{'if' if i == 0 else 'elif'} {sub_expr(cond, LEVEL_IFF)} then {sub_expr(then, LEVEL_IFF)}")
        out.append(f"else {sub_expr(e.otherwise, _COND)}")
        return " ".join(out)
    assert_never(e)


def format_expr(e: S.Expr) -> str:
    """An expression (term or formula) on one line, as it would stand on its own."""
    return sub_expr(e, _COND)


def iff_broken(prefix: str, left: S.Expr, right: S.Expr) -> str:
    """``prefix left ≡ right``, broken before each top-level ∨ of ``right`` when it is too long."""
    one = prefix + format_expr(S.Iff(left, right))
    if len(one) <= WIDTH or not isinstance(right, S.Or):
        return one
    head = prefix + sub_expr(left, LEVEL_IFF) + " ≡ "
    pad = " " * (len(head) - 2)
    parts = [sub_expr(p, _AND) for p in right.parts]
    return head + f"\n{pad}∨ ".join(parts)
