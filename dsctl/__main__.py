"""``python -m dsctl``."""

from .start import main

main()
