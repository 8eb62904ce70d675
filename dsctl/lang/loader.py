"""Loading a top file and everything it names (theories, mappings), parsed and checked once each;
and traces, checked against the theory they are about."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Union, assert_never

from .. import core as C
from ..diagnostics import Diagnostic, DsctlError, InputError, error
from ..numbers import long_numbers
from ..sources import SourceMap
from . import syntax as S
from .check import check_mapping, check_program, check_theory, check_trace
from .files import KIND_NAME, expect_kind, foreign, names_a_file, not_a_file, stamp
from .parse import kind_of, parse_file, parse_text

Definition = Union[C.TheoryDef, C.ProgramDef, C.MappingDef]
"""What a checked file defines: a .bat file a theory, a .golog file a program, a .map file a mapping."""


@dataclass
class Loaded:
    """One file, parsed and checked: ``definition`` is None when it has errors (and for a trace,
    which defines nothing by itself: it is checked against a theory, see :func:`load_trace`)."""

    path: str
    kind: str
    syntax: S.SourceFile | None
    definition: Definition | None
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def theory(self) -> C.TheoryDef | None:
        return self.definition if isinstance(self.definition, C.TheoryDef) else None

    @property
    def mapping(self) -> C.MappingDef | None:
        return self.definition if isinstance(self.definition, C.MappingDef) else None

    @property
    def program(self) -> C.ProgramDef | None:
        return self.definition if isinstance(self.definition, C.ProgramDef) else None


class Loader:
    """Reads files by path, relative paths resolved from the file that names them; remembers them."""

    def __init__(self, free_vars: str = "forall", sources: SourceMap | None = None) -> None:
        self.free_vars = free_vars
        self.sources = sources if sources is not None else SourceMap()  # the text of every file read
        self.files: dict[str, Loaded] = {}
        self.order: list[str] = []
        self.stamps: dict[str, bytes | None] = {}  # a digest of each file as it was read

    def current(self) -> bool:
        """Whether every file read is still as it was read (if not, a new Loader reads the new text)."""
        return all(stamp(k) == s for k, s in self.stamps.items())

    def _key(self, path: str | Path) -> str:
        try:
            return str(Path(path).resolve())
        except (OSError, RuntimeError):  # a symbolic link loop: said plainly when the file is read
            plain = not_a_file(Path(path))
            raise InputError(error("E002", f"{path} {plain or 'cannot be looked up'}")) from None

    def diagnostics(self) -> list[Diagnostic]:
        """Every diagnostic of every file read, each file once, in the order they were read."""
        out: list[Diagnostic] = []
        for k in self.order:
            out.extend(self.files[k].diagnostics)
        return out

    def load(self, path: str | Path, kind: str | None = None) -> Loaded:
        """``path`` parsed and checked (once), with the files it names."""
        with long_numbers():  # messages may quote a number of any size, also outside a command
            return self._load(path, kind)

    def _load(self, path: str | Path, kind: str | None) -> Loaded:
        key = self._key(path)
        if key in self.files:
            return self.files[key]
        kind = kind or kind_of(path)
        if kind is None:
            raise InputError(
                error("E003", f"{path}: unknown kind of file", hint="dsctl reads .bat, .golog, .map and .trace files")
            )
        self.stamps[key] = stamp(key)  # before reading: a change while it is read shows next time
        res = parse_file(path, kind, self.sources)
        loaded = Loaded(str(path), kind, res.tree, None, list(res.diagnostics))
        self.files[key] = loaded
        if res.tree is None:
            self.order.append(key)
            return loaded
        match res.tree:  # the kind of tree is the kind of file
            case S.TheoryFile():
                th, diags = check_theory(res.tree, self.free_vars, self.sources)
                loaded.diagnostics.extend(diags)
                if not any(d.is_error for d in loaded.diagnostics):
                    loaded.definition = th
            case S.MappingFile():
                self._mapping(loaded, res.tree)
            case S.ProgramFile():
                self._program(loaded, res.tree)
            case S.TraceFile():
                pass  # checked against its theory by whoever knows it (trace_checks, load_trace)
            case _:
                assert_never(res.tree)
        self.order.append(key)
        return loaded

    def _named(self, loaded: Loaded, d: S.Directive, kind: str) -> Loaded | None:
        base = Path(loaded.path).parent
        if "\0" in d.target:  # no file system can name it (os.stat raises ValueError, not OSError)
            loaded.diagnostics.append(
                error("E004", f"'{d.target}' cannot name a file: it holds a NUL character (\\0)", d.span)
            )
            return None
        target = base / d.target
        try:
            exists = target.is_file()
        except OSError:  # a name the file system cannot even look up (too long, ...)
            exists = False
        plain = not_a_file(target)
        if plain is not None:
            loaded.diagnostics.append(error("E004", f"'{d.target}' {plain}", d.span))
            return None
        if not exists:
            near = difflib.get_close_matches(Path(d.target).name, [p.name for p in base.glob("*")], n=1)
            loaded.diagnostics.append(
                error(
                    "E004",
                    f"cannot find '{d.target}' (looked in {base or '.'})",
                    d.span,
                    hint=f"did you mean '{near[0]}'?" if near else None,
                )
            )
            return None
        if kind_of(target) != kind:
            loaded.diagnostics.append(error("E004", f"'{d.target}' is not a .{kind} file", d.span))
            return None
        sub = self.load(target, kind)
        if sub.syntax is None and foreign(sub.diagnostics, self.sources.text_of(sub.path) or ""):
            # not a dsctl file at all (perhaps not the file meant): name it, but quote none of it
            sub.diagnostics = []
            loaded.diagnostics.append(
                error(
                    "E004",
                    f"'{d.target}' is not a dsctl {KIND_NAME[kind]}: it does not parse from its first statement",
                    d.span,
                    notes=[f"it was read from {target}"],
                )
            )
            return None
        if sub.definition is None:
            loaded.diagnostics.append(error("E005", f"'{d.target}' has errors (shown above)", d.span))
        return sub

    def _mapping(self, loaded: Loaded, tree: S.MappingFile) -> None:
        dirs = {d.kind: d for d in tree.directives}
        for want in ("high", "low"):
            if want not in dirs:
                loaded.diagnostics.append(
                    error(
                        "E006",
                        f"the mapping names no {want}-level theory",
                        S.Span(tree.path, 1, 1, 1, 2),
                        hint=f'add  {want} "file.bat";',
                    )
                )
        high = self._named(loaded, dirs["high"], "bat") if "high" in dirs else None
        low = self._named(loaded, dirs["low"], "bat") if "low" in dirs else None
        if high is None or low is None or high.theory is None or low.theory is None:
            return
        m, diags = check_mapping(tree, high.theory, low.theory, self.sources)
        loaded.diagnostics.extend(diags)
        if m is not None and not any(x.is_error for x in loaded.diagnostics):
            loaded.definition = m

    def _program(self, loaded: Loaded, tree: S.ProgramFile) -> None:
        dirs: dict[str, S.Directive] = {}
        for d in tree.directives:
            if d.kind in dirs:
                loaded.diagnostics.append(error("E300", f"a second '{d.kind}' line", d.span))
            dirs.setdefault(d.kind, d)
        mapping: C.MappingDef | None = None
        theory: C.TheoryDef | None = None
        failed = False
        if "mapping" in dirs:
            ml = self._named(loaded, dirs["mapping"], "map")
            if ml is None or ml.mapping is None:
                failed = True
            else:
                mapping = ml.mapping
                theory = mapping.high
        if "theory" in dirs:
            tl = self._named(loaded, dirs["theory"], "bat")
            if tl is None or tl.theory is None:
                failed = True
            elif theory is not None and tl.theory is not theory:
                loaded.diagnostics.append(
                    error(
                        "E310",
                        "the program's theory is not the high-level theory of its mapping",
                        dirs["theory"].span,
                        hint="a refined program runs on the mapping's high-level theory; drop the theory line",
                    )
                )
                failed = True
            else:
                theory = tl.theory
        if theory is None and not failed:
            loaded.diagnostics.append(
                error(
                    "E309",
                    "the program names no theory",
                    S.Span(tree.path, 1, 1, 1, 2),
                    hint='start it with  theory "robot.bat";',
                )
            )
        if theory is None or failed:
            return
        prog, diags = check_program(tree, theory, mapping, self.sources)
        loaded.diagnostics.extend(diags)
        if prog is not None and not any(x.is_error for x in loaded.diagnostics):
            loaded.definition = prog

    # ------------------------------------------------------------ conveniences that raise

    def require(self, path: str | Path, kind: str) -> Definition:
        """What ``path`` defines, which must be a file of ``kind``; raises with every diagnostic if it has errors."""
        expect_kind(path, kind)
        loaded = self.load(path, kind)
        if loaded.definition is None:
            raise DsctlError(self.diagnostics() or [error("E005", f"{path} has errors")])
        return loaded.definition

    def program(self, path: str | Path) -> C.ProgramDef:
        prog = self.require(path, "golog")
        assert isinstance(prog, C.ProgramDef)  # what a .golog file defines
        return prog

    def mapping(self, path: str | Path) -> C.MappingDef:
        m = self.require(path, "map")
        assert isinstance(m, C.MappingDef)  # what a .map file defines
        return m

    def theory(self, path: str | Path) -> C.TheoryDef:
        th = self.require(path, "bat")
        assert isinstance(th, C.TheoryDef)  # what a .bat file defines
        return th


def load_program(
    program: Path, mapping: Path | None, sources: SourceMap | None = None
) -> tuple[C.ProgramDef, C.MappingDef | None]:
    """A program and, with ``mapping``, the mapping it is refined or explained through (checked to fit)."""
    loader = Loader(sources=sources if sources is not None else SourceMap())
    prog = loader.program(program)
    if mapping is not None:
        m = loader.mapping(mapping)
        if prog.mapping is not None and prog.mapping is not m:
            raise InputError(
                error(
                    "E311",
                    f"{program} already names the mapping {prog.mapping.path}",
                    hint="drop --map, or the program's mapping line",
                )
            )
        if m.high is not prog.theory:
            if m.low is prog.theory:
                return prog, m  # a low-level program explained through a mapping
            raise InputError(
                error(
                    "E312",
                    f"the mapping {mapping} relates {m.high.path} to {m.low.path}; "
                    f"the program runs on {prog.theory.path}",
                )
            )
        prog = replace(prog, mapping=m)
    return prog, prog.mapping


def load_trace(
    source: str, theory: C.TheoryDef, sources: SourceMap | None = None
) -> list[tuple[C.ActionSig, tuple[C.Value, ...]]]:
    """A trace from a file path, or given inline (``"sonar(3), move(-1,0)"``); its text goes into ``sources``."""
    p = Path(source)
    try:
        is_file = p.is_file()
    except OSError:  # text too long to be a file name: it is the trace itself
        is_file = False
    if is_file:
        res = parse_file(p, "trace", sources)
    elif names_a_file(source):
        plain = not_a_file(p)
        raise InputError(error("E002", f"{source} {plain}" if plain else f"no such trace file: {source}"))
    else:
        res = parse_text(source, "trace", "<trace>", sources)
    if res.tree is None:
        raise DsctlError(res.diagnostics)  # the input is wrong: exit status 1
    assert isinstance(res.tree, S.TraceFile)
    steps, diags = check_trace(res.tree, theory)
    if any(d.is_error for d in diags):
        raise DsctlError(diags)
    return steps
