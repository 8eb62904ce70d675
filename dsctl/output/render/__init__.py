"""Human output: with progress.py the only code that imports rich. Results come in as values; these
modules decide how a person sees them (tables, side-by-side traces, small bar charts), one module
per kind of result, on the consoles of :mod:`.console`."""
