"""The resolved form of theories, formulas and programs that the engines evaluate.

The checker turns syntax trees into these nodes: every name is resolved (a variable, a constant, a
fluent atom, an action term, a definition call), every variable knows its sort, and programs know
which calls are primitive actions and which are procedures. Nodes compare by identity, so that they
serve as cheap cache keys.
"""

from .defs import *  # noqa: F403
from .expr import *  # noqa: F403
from .prog import *  # noqa: F403
from .symbols import *  # noqa: F403
from .values import *  # noqa: F403
from .walk import *  # noqa: F403
