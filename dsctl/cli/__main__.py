"""``python -m dsctl.cli``: the command line without the Ctrl-C guard of dsctl.start (``python -m dsctl`` has it)."""

from . import main

if __name__ == "__main__":  # pragma: no cover
    main()
