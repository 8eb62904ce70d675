"""``python -m dsctl``."""

from .cli import main

main()
