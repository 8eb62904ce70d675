"""The page every report is written into: the escaping of input text, the style sheet, the
hover script (it reads its data from a JSON block and writes only with ``textContent``) and the
safe JSON block itself."""

from __future__ import annotations

import base64
import hashlib
import html as _html
import json
from collections.abc import Iterable, Mapping


def esc(s: object) -> str:
    """``s`` as HTML text (quotes too, so it is safe in attributes)."""
    return _html.escape(str(s), quote=True)


def _json_script(data: object) -> str:
    text = json.dumps(data, ensure_ascii=True)
    text = text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return f'<script type="application/json" id="data">{text}</script>'


CSS = """
body{font:14px/1.4 system-ui,-apple-system,"Segoe UI",sans-serif;margin:1.5em;color:#1b1b1b;background:#fff}
h1{font-size:1.3em;margin:0 0 .4em} h2{font-size:1.1em;margin:1.4em 0 .4em}
.verdict{padding:.6em 1em;border-radius:6px;border-left:8px solid #888;background:#f4f4f4;margin:.6em 0}
.verdict.complete{border-color:#1a7f37;background:#e9f7ee} .verdict.impossible{border-color:#c62828;background:#fdecec}
.verdict.incomplete{border-color:#b08800;background:#fff8e1} .verdict.ok{border-color:#1a7f37;background:#e9f7ee}
.verdict.no{border-color:#c62828;background:#fdecec}
.verdict b.word{font-size:1.15em} .verdict ul{margin:.3em 0 0 1.2em;padding:0}
.scroll{overflow-x:auto;border:1px solid #ddd;border-radius:4px;padding:4px}
svg text{font:12px system-ui,sans-serif} svg .mono{font-family:ui-monospace,Menlo,Consolas,monospace}
.legend span{display:inline-block;margin-right:1.2em} .sw{display:inline-block;width:12px;height:12px;
vertical-align:middle;margin-right:4px;border:1px solid #999}
#info{background:#fffff4;border:1px solid #cc9;padding:.4em .8em;white-space:pre-wrap;
font:12px ui-monospace,Menlo,Consolas,monospace;min-height:3.2em;margin-top:.6em}
table{border-collapse:collapse;margin:.4em 0} td,th{padding:2px 8px;text-align:left;vertical-align:top}
th{border-bottom:1px solid #bbb} td.num{text-align:right;font-variant-numeric:tabular-nums}
.trace{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:12px}
.note{color:#8a6d00} .dim{color:#666}
@media print{#info{display:none} .scroll{overflow:visible;border:none} body{margin:0}}
"""

SCRIPT = """
(function(){
  var data = JSON.parse(document.getElementById('data').textContent);
  var info = document.getElementById('info');
  if (!info) return;
  function show(ev){
    var t = ev.target.closest ? ev.target.closest('[data-tip]') : null;
    if (!t) return;
    var k = t.getAttribute('data-tip');
    if (Object.prototype.hasOwnProperty.call(data.tips, k)) info.textContent = data.tips[k];
  }
  document.addEventListener('mouseover', show);
  document.addEventListener('focusin', show);
  document.body.setAttribute('data-ready', 'yes');
})();
"""

ERRORS = """
window.dsctlErrors = [];
window.addEventListener('error', function(e){ window.dsctlErrors.push(String(e.message));
  document.documentElement.setAttribute('data-errors', window.dsctlErrors.join(' | ')); });
"""


def script_hash(script: str) -> str:
    """The CSP source that lets exactly this inline script run: ``'sha256-…'`` of its text."""
    digest = hashlib.sha256(script.encode("utf-8")).digest()
    return f"'sha256-{base64.b64encode(digest).decode('ascii')}'"


def csp(*scripts: str) -> str:
    """The page's content security policy: nothing loads from anywhere, styles may be inline, and
    the only scripts that run are the page's own, named by their hashes. No inline handler
    (``onload=``, ``onerror=``) and no other script runs, so a slip in escaping the input's text
    does not make it run (issue 18, item 8)."""
    return f"default-src 'none'; style-src 'unsafe-inline'; script-src {' '.join(script_hash(s) for s in scripts)}"


def page(title: str, body: str, tips: Mapping[str, str]) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<meta http-equiv="Content-Security-Policy" content="{csp(ERRORS, SCRIPT)}">'
        f"<title>{esc(title)}</title><style>{CSS}</style><script>{ERRORS}</script></head>\n<body>\n"
        f"{body}\n{_json_script({'tips': dict(tips)})}<script>{SCRIPT}</script>\n</body></html>\n"
    )


def bullet_list(items: Iterable[str], prefix: str = "") -> str:
    items = list(items)
    if not items:
        return ""
    return "<ul>" + "".join(f"<li>{esc(prefix + i)}</li>" for i in items) + "</ul>"
