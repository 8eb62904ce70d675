"""The languages: grammars (lark), syntax trees, parsing, checking into core forms, the loader that
follows the files a file names, and the printer (``dsctl show``)."""
