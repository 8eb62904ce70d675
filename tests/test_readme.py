"""The README and docs/ stay true: the set-up commands match CI, every command shown prints what the
page says, the README stays an entrance, every relative link resolves, the language reference names
every terminal of the grammars, and the tutorial's hand-derived numbers are dsctl's."""

from __future__ import annotations

import re
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
GRAMMARS = ROOT / "grammars"


def setup_commands() -> list[str]:
    """The indented command lines of the 'Set up' section."""
    section = README.split("## Set up", 1)[1].split("\n## ", 1)[0]
    return [line.strip() for line in section.splitlines() if line.startswith("    ") and line.strip()]


def test_readme_has_exactly_two_setup_commands() -> None:
    cmds = setup_commands()
    assert len(cmds) == 2, cmds
    run, test = cmds
    assert "pip install ." in run and "dsctl " in run and "domains/robot/" in run
    assert "pytest" in test


def test_ci_runs_the_readme_test_command() -> None:
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    test = setup_commands()[1]
    assert test in [line.strip() for line in ci.splitlines()], "the README's test command must be .ci/run's"


def test_the_docs_are_the_ones_checked() -> None:
    """scripts/readme.py checks exactly the README and every page of docs/."""
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import readme
    finally:
        sys.path.pop(0)
    assert readme.documents() == DOCS
    assert {p.name for p in DOCS} >= {
        "README.md",
        "tutorial.md",
        "language.md",
        "cli.md",
        "ARCHITECTURE.md",
        "DESIGN.md",
    }


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_command_outputs_are_current(doc: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "readme.py"), "--check", str(doc.relative_to(ROOT))],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]


def test_readme_tour_shows_check_run_explain_verify() -> None:
    shown = set(re.findall(r"^\$ dsctl ([a-z-]+)", README, re.M))
    assert {"check", "run", "explain", "verify-mapping"} <= shown


def test_docs_show_every_command() -> None:
    shown: set[str] = set()
    for doc in DOCS:
        shown |= set(re.findall(r"^\$ dsctl ([a-z-]+)", doc.read_text(encoding="utf-8"), re.M))
    assert {"check", "show", "run", "explain", "verify-mapping", "export"} <= shown


def test_cli_reference_has_the_help_of_every_command() -> None:
    """docs/cli.md shows `dsctl COMMAND --help` for every command click knows (so the blocks check the options)."""
    from dsctl.cli import main

    cli_md = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    commands: list[str] = []
    for name, cmd in main.commands.items():
        subs = getattr(cmd, "commands", None)
        commands += [f"{name} {s}" for s in subs] if subs else [name]
    for c in commands:
        assert f"\n$ dsctl {c} --help\n" in cli_md, c
        assert f"\n## dsctl {c}\n" in cli_md, c


def test_readme_is_an_entrance() -> None:
    size = len(README.encode("utf-8"))
    assert size <= 13 * 1024, f"README.md is {size} bytes: move detail into docs/"


def _slug(heading: str) -> str:
    """The anchor GitHub gives a heading."""
    text = re.sub(r"[`*_]", lambda m: "_" if m.group() == "_" else "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6} (.+)$", text, re.M)}


def _links(path: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", path.read_text(encoding="utf-8"), flags=re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    return re.findall(r"\]\(([^)\s]+)\)", text)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_resolve(doc: Path) -> None:
    links = _links(doc)
    if doc.name in ("README.md", "tutorial.md", "cli.md", "language.md", "ARCHITECTURE.md"):
        assert links, f"{doc.name} links nowhere"
    for link in links:
        if re.match(r"[a-z]+:", link):
            continue
        target, _, anchor = link.partition("#")
        dest = (doc.parent / target).resolve() if target else doc
        assert dest.exists(), f"{doc.name}: the link {link} leads nowhere"
        if anchor:
            assert dest.suffix == ".md", f"{doc.name}: {link}: an anchor into a file that is not Markdown"
            assert anchor in _anchors(dest), f"{doc.name}: {link}: no heading with the anchor #{anchor}"


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_module_paths_named_in_the_docs_exist(doc: Path) -> None:
    """A page that names dsctl/x/y.py (or a folder dsctl/x/) names one that is there: the layout is documented as it is.
    dsctl/grammars/ is where an install puts the files of grammars/ (setup.py maps the one to the other)."""
    named = set(re.findall(r"\bdsctl/[\w/]*\w(?:\.py|/)", doc.read_text(encoding="utf-8")))
    installed = {"dsctl/grammars/": "grammars/"}
    missing = sorted(n for n in named if not (ROOT / installed.get(n, n)).exists())
    assert not missing, f"{doc.name} names modules that do not exist: {missing}"


def test_slug_is_githubs() -> None:
    assert _slug('1.1 Theories (a DS basic action theory, "BAT")') == "11-theories-a-ds-basic-action-theory-bat"
    assert _slug("dsctl verify-mapping") == "dsctl-verify-mapping"
    assert _slug("Traces (.trace)") == "traces-trace"


def _grammar_terminals() -> set[str]:
    """Every literal string of the grammars (keywords, operators, punctuation)."""
    out: set[str] = set()
    for g in GRAMMARS.glob("*.lark"):
        for line in g.read_text(encoding="utf-8").splitlines():
            code = line.split("//", 1)[0] if not line.lstrip().startswith("//") else ""
            code = re.sub(r"/(?:[^/\\\n]|\\.)+/", "", code)  # regular expressions are not literals
            out |= set(re.findall(r'"((?:[^"\\]|\\.)+)"', code))
    return out


def test_grammar_terminals_are_found() -> None:
    terms = _grammar_terminals()
    assert {"sort", "initially", "while", "↦", "|->", "≡", "<->", "π", "⟨", "〈"} <= terms
    assert len(terms) > 70


def test_language_reference_names_every_grammar_terminal() -> None:
    text = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    spans = re.findall(r"`([^`\n]+)`", text) + re.findall(r"<code>(.*?)</code>", text)
    spans = [s.replace("&#124;", "|").replace("&lt;", "<").replace("&gt;", ">") for s in spans]
    code = "\n".join(spans)
    missing = []
    for t in sorted(_grammar_terminals()) + ["//", "#", "/*", "*/"]:
        pattern = rf"(?<![\w]){re.escape(t)}(?![\w])" if t[0].isalpha() else re.escape(t)
        if not re.search(pattern, code):
            missing.append(t)
    assert not missing, f"docs/language.md does not show these terminals in code: {missing}"


def test_tutorial_expected_actions_is_the_hand_derivation() -> None:
    """docs/tutorial.md derives 980/369 actions for retry.golog and P(2) = .74, P(4) = .2052 by hand;
    the exact engine's bounded exploration must agree to within what it left unexplored."""
    from dsctl import api

    prog = api.load_program(str(ROOT / "domains" / "gripper" / "retry.golog"))
    an = api.analyse(api.explore(api.Engine(prog, exact=True), max_states=200, epsilon=1e-30))
    dist = an.length_distribution
    assert dist[2] == Fraction(37, 50) and dist[4] == Fraction(513, 2500)
    assert set(dist) <= set(range(2, 1000, 2))
    lower = sum(Fraction(k) * p for k, p in dist.items())
    hand = Fraction(980, 369)
    assert lower <= hand and hand - lower < Fraction(1, 10**15)
    assert "980/369" in (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
