"""``python -m dsctl``."""

from .start import main

if __name__ == "__main__":  # not again in a worker process, which imports this module under another name
    main()
