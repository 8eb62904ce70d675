"""Self-contained HTML reports: one file with inline SVG, CSS and a little script, no network and
no external assets, readable offline and printable.

Every text that comes from an input file (names, atoms, actions, messages quoting them) is escaped
with :func:`esc` before it is written; the script reads its data from a JSON block whose ``<``,
``>`` and ``&`` are escaped, and writes only with ``textContent``.

``page`` holds the page and the escaping, ``charts`` the SVG pictures, and one module per result
its report: ``explanation``, ``runs``, ``analysis``, ``verification``.
"""
