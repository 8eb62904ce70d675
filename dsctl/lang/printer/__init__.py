"""Syntax trees back to text, in the paper's notation, for ``dsctl show``: ``expr`` (terms and
formulas), ``program`` (programs), ``files`` (whole files).

The printer's contract is that what it prints parses back to the same tree (spans aside):
``parse(format_file(t)) == t`` for every tree the parser produces. It therefore parenthesises by the
grammar's precedence (loosest first: if-then-else term, ≡ (left-associative), ⊃ (right-associative),
∨, ∧, ¬ and quantifiers, comparisons, + -, * /, unary minus) and prints quantifier bodies in
parentheses, since a quantifier binds only the next unit. Comments are not kept.
"""

from .expr import format_expr
from .files import format_file, format_trace_actions
from .program import format_program

__all__ = ["format_expr", "format_program", "format_file", "format_trace_actions"]
