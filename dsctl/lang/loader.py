"""Loading a top file and everything it names (theories, mappings), parsed and checked once each."""

from __future__ import annotations

import difflib
import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path

from .. import core as C
from ..diagnostics import NOTE, Diagnostic, DsctlError, InputError, error
from ..numbers import long_numbers
from ..sources import SourceMap
from . import syntax as S
from .check import check_mapping, check_program, check_theory, check_trace
from .parse import kind_of, parse_file, parse_text


@dataclass
class Loaded:
    """One file, parsed and checked: ``definition`` is None when it has errors."""

    path: str
    kind: str
    syntax: S.SourceFile | None
    definition: object | None
    diagnostics: list[Diagnostic] = field(default_factory=list)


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
        return all(_stamp(k) == s for k, s in self.stamps.items())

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
        self.stamps[key] = _stamp(key)  # before reading: a change while it is read shows next time
        res = parse_file(path, kind, self.sources)
        loaded = Loaded(str(path), kind, res.tree, None, list(res.diagnostics))
        self.files[key] = loaded
        if res.tree is None:
            self.order.append(key)
            return loaded
        if kind == "bat":
            assert isinstance(res.tree, S.TheoryFile)
            th, diags = check_theory(res.tree, self.free_vars, self.sources)
            loaded.diagnostics.extend(diags)
            if not any(d.is_error for d in loaded.diagnostics):
                loaded.definition = th
        elif kind == "map":
            assert isinstance(res.tree, S.MappingFile)
            self._mapping(loaded, res.tree)
        elif kind == "golog":
            assert isinstance(res.tree, S.ProgramFile)
            self._program(loaded, res.tree)
        self.order.append(key)
        return loaded

    def _named(self, loaded: Loaded, d: S.Directive, kind: str) -> Loaded | None:
        base = Path(loaded.path).parent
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
        if sub.syntax is None and _foreign(sub, self.sources):
            # not a dsctl file at all (perhaps not the file meant): name it, but quote none of it
            sub.diagnostics = []
            loaded.diagnostics.append(
                error(
                    "E004",
                    f"'{d.target}' is not a dsctl {_KIND_NAME[kind]}: it does not parse from its first statement",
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
        if high is None or low is None or high.definition is None or low.definition is None:
            return
        m, diags = check_mapping(tree, high.definition, low.definition, self.sources)  # type: ignore[arg-type]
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
            if ml is None or ml.definition is None:
                failed = True
            else:
                mapping = ml.definition  # type: ignore[assignment]
                theory = mapping.high  # type: ignore[union-attr]
        if "theory" in dirs:
            tl = self._named(loaded, dirs["theory"], "bat")
            if tl is None or tl.definition is None:
                failed = True
            elif theory is not None and tl.definition is not theory:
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
                theory = tl.definition  # type: ignore[assignment]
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

    def require(self, path: str | Path, kind: str) -> object:
        _expect_kind(path, kind)
        loaded = self.load(path, kind)
        if loaded.definition is None:
            raise DsctlError(self.diagnostics() or [error("E005", f"{path} has errors")])
        return loaded.definition

    def program(self, path: str | Path) -> C.ProgramDef:
        return self.require(path, "golog")  # type: ignore[return-value]

    def mapping(self, path: str | Path) -> C.MappingDef:
        return self.require(path, "map")  # type: ignore[return-value]

    def theory(self, path: str | Path) -> C.TheoryDef:
        return self.require(path, "bat")  # type: ignore[return-value]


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


_KIND_NAME = {"bat": "theory", "golog": "program", "map": "mapping", "trace": "trace"}


def not_a_file(target: Path) -> str | None:
    """Why ``target`` cannot be read as a file, said plainly: a folder, a symbolic link that loops
    or leads nowhere; None otherwise (also when it does not exist: that has its own message)."""
    import errno
    import os

    try:
        os.stat(target)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "is a symbolic link that leads back to itself (a loop)"
        if os.path.islink(target):
            return "is a symbolic link to a file that does not exist"
        return None
    if target.is_dir():
        return "is a folder, not a file"
    return None


def _foreign(sub: Loaded, sources: SourceMap) -> bool:
    """A file that fails to parse already in its first statement: not dsctl source."""
    errors = [e for e in sub.diagnostics if e.is_error and e.span is not None]
    if not errors or errors[0].code in ("E107",):
        return False
    text = sources.text_of(sub.path) or ""
    first_end = _first_statement_end(text)
    return errors[0].span.start < first_end  # type: ignore[union-attr]


def _first_statement_end(text: str) -> int:
    """Where the first ';' outside comments and strings is (the end of the text if none)."""
    i, n = 0, len(text)
    while i < n:
        if text.startswith("//", i) or text[i] == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
        elif text[i] == '"':
            j = text.find('"', i + 1)
            i = n if j < 0 else j + 1
        elif text[i] == ";":
            return i
        else:
            i += 1
    return n


def _names_a_file(source: str) -> bool:
    """Text that is meant as a file name rather than an inline trace: it names a folder or a
    symbolic link, ends in .trace or .json, or has a '/' and no parenthesis (an inline trace of
    actions with arguments always has one)."""
    s = source.strip()
    if not s or "\n" in s:
        return False
    try:
        if Path(s).is_dir() or Path(s).is_symlink():
            return True
    except OSError:
        return False
    if s.endswith((".trace", ".json")):
        return True
    return "/" in s and "(" not in s and not s.startswith(("[", "<", "⟨"))


def _stamp(path: str) -> bytes | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).digest()
    except OSError:
        return None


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
    elif _names_a_file(source):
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


WHAT = {"bat": "a theory", "golog": "a program", "map": "a mapping", "trace": "a trace"}


def _expect_kind(path: str | Path, kind: str) -> None:
    """A usage error, saying what to do instead, when a command is given the wrong kind of file."""
    got = kind_of(path)
    if got is None or got == kind:
        return
    plain = not_a_file(Path(path))
    if plain is not None:  # a folder or a broken link: that is what is wrong, whatever its name says
        raise InputError(error("E002", f"{path} {plain}"))
    hint = None
    if kind == "golog" and got == "bat":
        progs = _programs_naming(Path(path))
        hint = "for example: dsctl run " + progs[0] if progs else 'a program names its theory:  theory "…";'
        raise InputError(error("E006", f"{path} is a theory, not a program: run a program that names it", hint=hint))
    elif kind == "golog" and got == "map":
        hint = "run the high-level program with --map " + str(path)
    elif kind == "golog" and got == "trace":
        hint = f"explain it: dsctl explain trace {path} --program PROGRAM"
    raise InputError(
        error("E006", f"{path} is {WHAT.get(got, got)}, not {WHAT.get(kind, kind)}: {_verb(kind)}", hint=hint)
    )


def _verb(kind: str) -> str:
    return {"golog": "this command runs a program", "map": "this command needs a mapping"}.get(
        kind, f"this command needs {WHAT.get(kind, kind)}"
    )


def _programs_naming(theory: Path, limit: int = 3) -> list[str]:
    """The programs next to a theory that name it (by the text of their theory line)."""
    out = []
    try:
        for p in sorted(theory.parent.glob("*.golog")):
            try:
                head = p.read_text(encoding="utf-8", errors="replace")[:4000]
            except OSError:
                continue
            if f'"{theory.name}"' in head:
                out.append(str(p))
            if len(out) >= limit:
                break
    except OSError:
        return []
    return out


def trace_checks(loader: Loader) -> list[Diagnostic]:
    """The traces among the loaded files, checked against the theory they are about when the other
    files name exactly one (the low-level theory of a mapping, a program's theory, or a theory);
    otherwise a note that only their syntax was checked."""
    traces = [loader.files[k] for k in loader.order if loader.files[k].kind == "trace" and loader.files[k].syntax]
    if not traces:
        return []
    theories: list[C.TheoryDef] = []
    for k in loader.order:
        d = loader.files[k].definition
        th = (
            d.low
            if isinstance(d, C.MappingDef)
            else (d.mapping.low if d.mapping is not None else d.theory)
            if isinstance(d, C.ProgramDef)
            else d
            if isinstance(d, C.TheoryDef)
            else None
        )
        if th is not None and all(th is not t for t in theories):
            theories.append(th)
    # a theory that another one refines to (a mapping's high-level theory) is not the traces' theory
    maps = [d for d in (loader.files[k].definition for k in loader.order) if isinstance(d, C.MappingDef)]
    highs = {id(m.high) for m in maps}
    lows = [t for t in theories if id(t) not in highs]
    out: list[Diagnostic] = []
    for t in traces:
        assert isinstance(t.syntax, S.TraceFile)
        if len(lows) == 1:
            _, diags = check_trace(t.syntax, lows[0])
            out.extend(diags)
        else:
            why = "no theory was given" if not lows else f"{len(lows)} theories were given"
            out.append(
                Diagnostic(
                    NOTE,
                    "N001",
                    f"{t.path}: only its syntax was checked ({why}): a trace does not name its theory",
                    None,
                    (),
                    f"give its theory or program too: dsctl check THEORY.bat {t.path}",
                    (),
                )
            )
    return out


def model_checks(theory: C.TheoryDef, max_instances: int = 5000) -> list[Diagnostic]:
    """What evaluating a theory in its initial worlds shows: initial alternatives that are not true in
    their closed-world reading, likelihood and oi axioms that define no unique value, likelihoods
    that do not sum to 1, effects that leave a sort. Each problem once (by code and place)."""
    import itertools

    from ..diagnostics import ModelError
    from ..semantics.model import Model

    out: list[Diagnostic] = []
    seen: set[tuple[str, object]] = set()

    def note(exc: ModelError) -> None:
        for d in exc.diagnostics:
            key = (d.code, d.span)
            if key not in seen:
                seen.add(key)
                out.append(d)

    model = Model(theory)
    try:
        worlds = [w for w, _ in model.initial_belief()]
    except ModelError as exc:
        note(exc)
        return out
    out.extend(_initial_weights_check(theory, model))
    budget = max_instances
    for act in theory.actions.values():
        doms = [p.sort.values if p.sort.finite else () for p in act.agent_params]
        for args in itertools.islice(itertools.product(*doms), budget):
            budget -= 1
            for w in worlds:
                try:
                    nat = model.nature(act, tuple(args), w)
                    for g, _ in nat:
                        model.do(g, w)
                except ModelError as exc:
                    note(exc)
    if theory.oi is not None:
        try:
            ground = model.all_ground_actions()
            if len(ground) <= 400:
                for g in ground:
                    model.oi_class(g)
        except ModelError as exc:
            note(exc)
    return out


def _initial_weights_check(theory: C.TheoryDef, model: object) -> list[Diagnostic]:
    """A warning when initial weights are written but do not sum to 1: say how they are read."""
    from fractions import Fraction

    from ..diagnostics import warning
    from ..semantics.model import Model

    assert isinstance(model, Model)
    if not any(alt.weight is not None for alt in theory.initial):
        return []  # no weights written: the alternatives are equally likely, as documented
    raw = model.initial_weights()
    total = sum(raw.values(), Fraction(0))
    if total == 1:
        return []
    written = []
    for alt in theory.initial:
        if alt.weight is not None and not alt.generators:
            v = model.ev.ev(alt.weight, {}, model.empty_world)
            if isinstance(v, (int, Fraction)) and not isinstance(v, bool):
                written.append(f"{C.format_value(v)} as {C.format_value(Fraction(v) / total)}")
    read = ", ".join(written[:6]) + (", ..." if len(written) > 6 else "") if written else "normalised"
    return [
        warning(
            "W310",
            f"the initial weights sum to {C.format_value(total)}, not 1",
            theory.initial[0].span,
            notes=(f"they are read as relative weights, each divided by their sum: {read}",),
            hint="write weights that sum to 1 to say so, or 'uniform {...}' for equally likely worlds",
        )
    ]


def check_paths(
    paths: list[str], *, deep: bool = True, free_vars: str = "forall", sources: SourceMap | None = None
) -> tuple[Loader, list[Diagnostic]]:
    """``dsctl check``: every diagnostic of the files and of the files they name."""
    with long_numbers():
        return _check_paths(paths, deep, free_vars, sources)


def _check_paths(
    paths: list[str], deep: bool, free_vars: str, sources: SourceMap | None
) -> tuple[Loader, list[Diagnostic]]:
    loader = Loader(free_vars, sources)
    for p in paths:
        loader.load(p)
    diags = loader.diagnostics()
    if not any(d.is_error for d in diags):
        diags.extend(trace_checks(loader))
    if deep:
        for key in loader.order:
            ld = loader.files[key]
            if ld.kind == "bat" and ld.definition is not None:
                diags.extend(model_checks(ld.definition))  # type: ignore[arg-type]
    return loader, diags
