"""Bad .gol input: every error is reported as FILE:LINE:COL: message, then the source line and a caret,
with exit status 2 and never a Python traceback."""
from __future__ import annotations

import os
import re
import subprocess
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from tgolc.compiler.semantics.limits import MAX_PROGRAM_BYTES

from tests.support import TGOLC, run_cli


@dataclass(frozen=True)
class Bad:
    id: str
    files: dict  # name -> text (str) or raw bytes; the first one is given to the CLI
    line: int | None  # None: any position in the file will do (there is no single right one)
    col: int | None
    message: str  # a regular expression the message (after "FILE:LINE:COL: ") must match
    where: str | None = None  # the file the error is in, if not the first
    marks: tuple = field(default=())
    also: tuple = ()  # other acceptable (line, col) positions


def xfail(reason: str):
    return (pytest.mark.xfail(reason="BUG: " + reason, strict=True),)


BAD = [
    Bad("syntax-error", {"p.gol": "action a(t);\nmain { a(1) ;; }\n"}, 2, 14, r"syntax error: unexpected ';'"),
    Bad("unexpected-character", {"p.gol": "action a(t);\nmain { a(1) $ }\n"}, 2, 13,
        r"syntax error: unexpected character '\$'"),
    # the end of a file that ends with a newline: at the end of its last line, or just past the newline
    Bad("unexpected-eof", {"p.gol": "action a(t);\nmain { a(1)\n"}, 2, 12, r"syntax error: unexpected end of file",
        also=((3, 1),)),
    Bad("unexpected-eof-no-newline", {"p.gol": "action a(t);\nmain { a(1);"}, 2, 13,
        r"syntax error: unexpected end of file"),
    Bad("misplaced-keyword", {"p.gol": "action a(t);\nmain { a(1) endproc }\n"}, 2, 13,
        r"syntax error: unexpected 'endproc'"),
    Bad("unknown-name", {"p.gol": "action a(t);\nmain { a(foo) }\n"}, 2, 10, r"error: unknown name `foo`"),
    Bad("unknown-action", {"p.gol": "action go(t);\nmain { og(1) }\n"}, 2, 8,
        r"error: unknown action or procedure `og`"),
    Bad("unknown-sort", {"p.gol": "action a(s: Colour, t);\nmain { a(1) }\n"}, 1, 10, r"error: unknown sort `Colour`"),
    Bad("unknown-fluent-in-initially", {"p.gol": "action a(t);\ninitially lit;\nmain { a(1) }\n"}, 2, 1,
        r"error: unknown fluent `lit`"),
    Bad("wrong-arity", {"p.gol": "action a(t);\nmain { a(1, 2) }\n"}, 2, 8, r"error: `a` takes 1 argument, given 2"),
    Bad("wrong-arity-relation", {"p.gol": "sort S = {x};\nrelation r(S);\naction a(t);\nmain { ?(r(x, x)); a(1) }\n"},
        4, 10, r"error: `r` takes 1 argument, given 2"),
    Bad("sort-mismatch", {"p.gol": "sort S = {x, y};\naction a(s: S, t);\nmain { a(3, 2) }\n"}, 3, 10,
        r"error: sort mismatch: expected a S, found `3` \(a number\)"),
    Bad("sort-mismatch-objects", {"p.gol": "sort S = {x};\nsort T = {y};\naction a(t);\nmain { ?(x = y); a(1) }\n"},
        4, 10, r"error: sort mismatch: `x` is a S, `y` is a T"),
    Bad("relational-fluent-as-value", {"p.gol": "fluent f { true after a(t); }\naction a(t);\nmain { a(f) }\n"},
        3, 10, r"error: `f` is a relational fluent: it is true or false, not a value"),
    Bad("functional-fluent-as-formula", {"p.gol": "fluent g: number { initially 0; }\naction a(t);\nmain { ?(g); a(1) }\n"},
        3, 10, r"error: `g` is a functional fluent: it has a value, not a truth value"),
    Bad("number-as-formula", {"p.gol": "action a(t);\nmain { ?(1 + 2); a(1) }\n"}, 2, 10,
        r"error: expected a formula .*found a number"),
    Bad("non-linear-product", {"p.gol": "action a(t);\nmain { pi x, y [ ?(x >= 0 and y >= 0); a(x * y) ] }\n"},
        2, 42, r"error: non-linear term: both factors of this product may vary"),
    Bad("non-linear-division", {"p.gol": "action a(t);\nmain { pi x [ ?(x >= 1); a(1 / x) ] }\n"}, 2, 28,
        r"error: non-linear term: division by a quantity that may vary"),
    Bad("division-by-zero", {"p.gol": "action a(t);\nmain { a(1 / 0) }\n"}, 2, 14, r"error: division by zero"),
    Bad("action-without-time", {"p.gol": "sort S = {x, y};\naction a(s: S);\nmain { a(x) }\n"}, 2, 1,
        r"error: action `a` has no time argument"),
    Bad("untyped-action-parameter", {"p.gol": "action a(s, t);\nmain { a(1, 2) }\n"}, 1, 10,
        r"error: action parameter `s` needs a sort"),
    Bad("untyped-fluent-parameter", {"p.gol": "fluent f(x) { true after a(t); }\naction a(t);\nmain { a(1) }\n"},
        1, 10, r"error: fluent parameter `x` needs a sort"),
    Bad("duplicate-declaration", {"p.gol": "action a(t);\naction a(t);\nmain { a(1) }\n"}, 2, 1,
        r"error: `a` is declared twice"),
    Bad("duplicate-object", {"p.gol": "sort S = {x};\nsort T = {x};\naction a(t);\nmain { a(1) }\n"}, 2, 11,
        r"error: `x` is declared twice"),
    Bad("duplicate-parameter", {"p.gol": "action a(t);\nproc p(x, x) a(x) endproc\nmain { p(1, 2) }\n"}, 2, 11,
        r"error: parameter `x` is named twice"),
    Bad("reserved-name", {"p.gol": "action now(t);\nmain { now(1) }\n"}, 1, 1, r"(syntax )?error: `now` is (reserved|a keyword)", also=((1, 8),)),
    Bad("second-main", {"p.gol": "action a(t);\nmain { a(1) }\nmain { a(2) }\n"}, 3, 1, r"error: a second main program"),
    Bad("fluent-given-a-table", {"p.gol": "fluent f { true after a(t); }\naction a(t);\nf;\nmain { a(1) }\n"}, 3, 1,
        r"error: `f` is a fluent; only relations and functions have tables"),
    Bad("no-initial-value", {"p.gol": "fluent g: number { = 1 after a(t); }\naction a(t);\nmain { a(1) }\n"}, 1, 1,
        r"error: no initial value for g"),
    Bad("value-effect-on-relational-fluent", {"p.gol": "fluent f { = 1 after a(t); }\naction a(t);\nmain { a(1) }\n"},
        1, 12, r"error: `f` is a relational fluent: its effects are `true after \.\.\.`"),
    Bad("effect-time-not-a-variable", {"p.gol": "fluent f { true after a(1); }\naction a(t);\nmain { a(1) }\n"},
        1, 25, r"error: the time argument of an effect's action is a new variable"),
    Bad("start-without-value", {"p.gol": "action a(t);\ninitially start;\nmain { a(1) }\n"}, 2, 1,
        r"error: give the start time"),
    Bad("variable-of-two-sorts",
        {"p.gol": "sort S = {x};\nsort T = {y};\nrelation r(S);\nrelation q(T);\naction a(t);\n"
                  "main { ?(some v (r(v) and q(v))); a(1) }\n"}, 6, 15, r"error: variable `v` is used both as S and as T"),
    Bad("function-table-conflict",
        {"p.gol": "sort S = {x, y};\nfunction f(S): number;\nf(x) = 1;\nf(x) = 2;\naction a(t);\nmain { a(1) }\n"},
        4, 1, r"error: f\(x\) is 1 already; this gives 2"),
    Bad("function-rule-conflict",
        {"p.gol": "sort S = {x, y};\nfunction f(S, S): number;\nf(x, y) = 1;\nf(y, x) = 2;\nf(l, l') = f(l', l);\n"
                  "action a(t);\nmain { a(1) }\n"}, 5, 1, r"error: f\(.*\) is [12] already; this gives [12]"),
    Bad("include-missing-file", {"p.gol": 'include "missing.gol";\naction a(t);\nmain { a(1) }\n'}, 1, 1,
        r"file error: no such file: .*missing\.gol"),
    Bad("include-directory", {"p.gol": 'include "sub";\naction a(t);\nmain { a(1) }\n', "sub/x.gol": "action b(t);\n"},
        1, 1, r"file error: .*sub is a directory"),
    Bad("include-self", {"p.gol": 'include "p.gol";\naction a(t);\nmain { a(1) }\n'}, 1, 1, r"syntax error: include cycle"),
    Bad("include-cycle", {"p.gol": 'include "q.gol";\naction a(t);\nmain { a(1) }\n', "q.gol": 'include "p.gol";\n'},
        1, 1, r"syntax error: include cycle", where="q.gol"),
    Bad("error-in-included-file", {"p.gol": 'include "sub/inc.gol";\nmain { a(1) }\n',
                                   "sub/inc.gol": "action a(t);\naction b(t) poss zzz;\n"},
        2, 18, r"error: unknown name `zzz`", where="sub/inc.gol"),
    Bad("runtime-unbound-variable", {"p.gol": "relation job(number);\njob(3);\naction a(t);\n"
                                              "main { pi d [ ?(d > 2 and job(d)); a(d) ] }\n"},
        4, 17, r"error: `d` is used before anything binds it"),
    Bad("runtime-conflicting-effects", {"p.gol": "fluent g: number { initially 0; = 1 after a(t); = 2 after a(t); }\n"
                                                 "action a(t);\nmain { a(1) }\n"},
        1, 49, r"error: two effects give g different values after a"),
    Bad("tab-before-error", {"p.gol": "action a(t);\nmain {\n\ta(1);\n\ta(x)\n}\n"}, 4, 4, r"error: unknown name `x`"),
    Bad("non-ascii-before-error", {"p.gol": "action a(t);\nmain { ?(1 ≤ 2); b(1) }\n"}, 2, 18,
        r"error: unknown action or procedure `b`"),
    Bad("crlf-line-ends", {"p.gol": "action a(t);\r\nmain { b(1) }\r\n"}, 2, 8, r"error: unknown action or procedure `b`"),
    # ---- a misspelt object in a fact, a top-level `initially` or an effect pattern would be a variable over
    # the whole sort (`w(suee);` true of everyone): refused, with the object it is close to
    Bad("misspelt-object-in-fact", {"p.gol": "sort Person = {sue, bill};\nrelation wantsCoffee(Person, number, number);\n"
                                             "wantsCoffee(suee, 1, 2);\naction a(t);\nmain { a(1) }\n"}, 3, 13,
        r"error: `suee` is not an object of sort Person"),
    Bad("misspelt-object-in-initially", {"p.gol": "sort P = {sue, bill};\nfluent w(x: P) { }\ninitially w(suee);\n"
                                                  "action a(t);\nmain { a(1) }\n"}, 3, 13,
        r"error: `suee` is not an object of sort P"),
    Bad("misspelt-object-in-effect", {"p.gol": "sort P = {sue, bill};\nfluent w(x: P) { true after go(suee, t); }\n"
                                               "action go(p: P, t);\nmain { go(sue, 1) }\n"}, 2, 32,
        r"error: `suee` is not an object of sort P"),
    # ---- the initial situation is a closed world (the paper's): a top-level `initially` is a fact, never a
    # disjunction of facts; the message says why rather than "unexpected 'or'"
    Bad("initially-disjunction", {"p.gol": "fluent a;\nfluent b;\naction go(t);\ninitially a or b;\nmain { go(1) }\n"},
        4, 13, r"syntax error: `initially` gives facts, not `or` of facts: the initial situation is a closed world"),
    Bad("initially-implication", {"p.gol": "sort S = {x};\nfluent a(s: S);\nfluent b;\naction go(t);\n"
                                           "initially a(x) => b;\nmain { go(1) }\n"},
        5, 16, r"syntax error: `initially` gives facts, not `=>` of facts: .*closed world"),
    Bad("initially-conjunction", {"p.gol": "fluent a;\nfluent b;\naction go(t);\ninitially a and b;\nmain { go(1) }\n"},
        4, 13, r"syntax error: `initially` gives one fact; a conjunction is several facts"),
    # ---- poss(a(...)) in formulas and exogenous actions (issue 14)
    Bad("poss-cycle", {"p.gol": "action a(t) poss poss(b(t));\naction b(t) poss poss(a(t));\nmain { a(1) }\n"}, 1, 1,
        r"error: the precondition of `a` depends on itself through `poss` \(a -> b -> a\)"),
    Bad("poss-of-a-fluent", {"p.gol": "fluent f;\naction a(t);\nmain { ?(poss(f)); a(1) }\n"}, 3, 15,
        r"error: `f` is a fluent, not an action"),
    Bad("poss-of-an-unknown-action", {"p.gol": "action a(t);\nmain { ?(poss(b(1))); a(1) }\n"}, 2, 15,
        r"error: unknown action `b`"),
    Bad("poss-without-the-time", {"p.gol": "action a(t);\nmain { ?(poss(a)); a(1) }\n"}, 2, 15,
        r"error: `a` takes 1 argument, given 0"),
    Bad("poss-as-a-term", {"p.gol": "action a(t);\nmain { ?(poss(a(1)) = 1); a(1) }\n"}, 2, 10,
        r"error: expected a term \(an object or a number\), found a formula"),
    Bad("program-performs-an-exogenous-action", {"p.gol": "exogenous action alarm(t);\naction a(t);\nmain { alarm(1); a(1) }\n"},
        3, 8, r"error: `alarm` is an exogenous action: the world performs it, not the program"),
    # ---- errors about the file as a whole
    # regression (142a2d9): these two were reported as `tgolc: error: ...` without FILE:LINE:COL
    Bad("missing-main", {"p.gol": "action a(t);\nproc p a(1) endproc\n"}, None, None, r"error: .*main"),
    Bad("empty-file", {"p.gol": ""}, 1, 1, r"error: .*(main|empty)"),
    # regression: reported without the line and column of the bad byte
    Bad("non-utf8-file", {"p.gol": b"action a(t);\n% caf\xe9\nmain { a(1) }\n"}, 2, 6, r"syntax error: .*UTF-8"),
    # regression (142a2d9): reported without a location (Resolver.domain raised ResolveError with span None)
    Bad("rule-variable-over-numbers", {"p.gol": "relation r(number);\nr(x);\naction a(t);\nmain { a(1) }\n"}, 2, 3,
        r"error: .*a rule variable must range over a finite sort", also=((2, 1),)),
    Bad("keyword-declared-as-name", {"p.gol": "action if(t);\nmain { if(1) }\n"}, 1, 8, also=((1, 1),),
        # regression: keywords were reserved only after parsing, so the error was shown at 2:14
        message=r"(syntax error: unexpected 'if'|(syntax )?error: `if` is (reserved|a keyword))"),
    Bad("keyword-declared-unused", {"p.gol": "action if(t);\nmain { nil }\n"}, 1, 1,
        r"(syntax )?error: `if` is (reserved|a keyword)", also=((1, 8),)),
    Bad("keyword-procedure", {"p.gol": "action a(t);\nproc endif a(1) endproc\nmain { endif }\n"}, 2, 1,
        r"(syntax )?error: `endif` is (reserved|a keyword)", also=((2, 6),)),
    # ---- regression (142a2d9): SourceFile.line used str.splitlines, which also splits at \f, \v, \x1c-\x1e,
    # \x85, U+2028 and U+2029 while lark counts only \n, so the excerpt showed the wrong source line and the
    # end-of-file position was one line too far
    Bad("form-feed-before-error", {"p.gol": "action a(t);\n\f\nmain { b(1) }\n"}, 3, 8,
        r"error: unknown action or procedure `b`"),
    Bad("line-separator-in-comment", {"p.gol": "% note\u2028more\naction a(t);\nmain { b(1) }\n"}, 3, 8,
        r"error: unknown action or procedure `b`"),
    Bad("form-feed-then-eof", {"p.gol": "action a(t);\n\f\nmain { a(1)"}, 3, 12, r"syntax error: unexpected end of file"),
    # ---- a UTF-8 byte order mark at the start of a file is ignored (regression: it was an unexpected
    # character at 1:1): the columns of the first line do not count it
    Bad("byte-order-mark-then-error", {"p.gol": "\ufeffaction a(t) zz;\nmain { a(1) }\n"}, 1, 13,
        r"syntax error: unexpected 'zz'"),
    Bad("byte-order-mark-then-bad-byte", {"p.gol": b"\xef\xbb\xbfaction a(t); \xff\nmain { a(1) }\n"}, 1, 14,
        r"syntax error: the file is not UTF-8 text: byte 0xff"),
    Bad("byte-order-mark-in-included-file", {"p.gol": 'include "q.gol";\nmain { a(1) }\n',
                                             "q.gol": "\ufeffaction a(t) poss zz;\n"}, 1, 18, r"error: unknown name `zz`",
        where="q.gol"),
    Bad("byte-order-mark-not-at-the-start", {"p.gol": "action a(t);\n\ufeffmain { a(1) }\n"}, 2, 1,
        r"syntax error: unexpected character '\\ufeff'"),
    # ---- nesting beyond the stated limit (docs/language.md, section 2.5), refused where it passes it
    # (regression: `tgolc: error: the program is nested too deeply to process`, without a place)
    Bad("nested-too-deeply", {"p.gol": "action a(t);\nmain { a(" + "-" * 6000 + "1) }\n"}, 2, 5006,
        r"error: the program is nested more than 5000 levels deep here"),
]


def _materialise(bad: Bad, tmp_path: Path) -> tuple[Path, Path]:
    for name, text in bad.files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_bytes(text.encode("utf-8"))
    main = tmp_path / next(iter(bad.files))
    where = tmp_path / (bad.where or next(iter(bad.files)))
    return main, where


def _source_line(path: Path, number: int) -> str:
    lines = path.read_bytes().decode("utf-8", errors="replace").removeprefix("\ufeff").split("\n")
    return lines[number - 1].rstrip("\r") if number <= len(lines) else ""


def _assert_report(err: str, where: Path, bad: Bad) -> None:
    assert "Traceback" not in err
    lines = err.splitlines()
    assert lines, "nothing on stderr"
    head = re.match(r"^(.*):(\d+):(\d+): (.*)$", lines[0])
    assert head, f"first line is not FILE:LINE:COL: ...: {lines[0]!r}"
    shown, line, col, message = head.group(1), int(head.group(2)), int(head.group(3)), head.group(4)
    assert Path(shown).resolve() == where.resolve()
    if bad.line is not None:
        assert (line, col) in ((bad.line, bad.col), *bad.also), lines[0]
    assert re.match(bad.message, message), message
    source = _source_line(where, line)
    assert len(lines) >= 3, err
    caret = lines[2]
    assert caret.startswith("    ") and caret[4:].lstrip(" \t").startswith("^")
    offsets = _offsets(source)
    under = [(first, lead) for first, lead in _windows(lines[1], source, offsets)
             if caret.index("^") == 4 + lead + offsets[col - 1] - offsets[first]]  # the caret's column first: cheap
    assert any(_caret_fits(caret, col, source, first, lead) for first, lead in under), (lines, source)


def _caret_fits(caret: str, col: int, source: str, first: int, lead: int) -> bool:
    """Is the caret under column `col` of `source`, shown from its character `first` after `lead` marks?"""
    before = source[first:col - 1]
    return (caret.index("^") == 4 + lead + len(_escaped(before))
            and caret[4 + lead:caret.index("^")] == "".join(ch if ch == "\t" else " " * len(_escaped(ch)) for ch in before))


def _offsets(source: str) -> list[int]:
    """offsets[i]: where the escaped form of source[i:] starts in the escaped source."""
    offsets = [0]
    for ch in source:
        offsets.append(offsets[-1] + len(_escaped(ch)))
    return offsets


EXCERPT = 100  # characters of a source line an excerpt shows at most (compiler/source.py)


def _escaped(text: str) -> str:
    """A source line as an error shows it: control and format characters (terminal escapes, a byte order
    mark, bidirectional overrides) and line separators as Python escapes; tabs as they are."""
    def one(ch: str) -> str:
        if ch == "\t" or ch.isprintable() and unicodedata.category(ch) not in ("Cf", "Zl", "Zp"):
            return ch
        return f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}"
    return "".join(map(one, text))


def _windows(excerpt_line: str, source: str, offsets: list[int]) -> list[tuple[int, int]]:
    """Where the shown text may come from, as (index in `source` of the first character shown, length
    of the `...` before it): the whole line escaped, or, for a line of more than EXCERPT characters, at
    most EXCERPT of them, marked `...` where cut."""
    assert excerpt_line.startswith("    ")
    shown = excerpt_line[4:]
    if len(source) <= EXCERPT:
        assert shown == _escaped(source)
        return [(0, 0)]
    body = shown.removeprefix("...").removesuffix("...")
    lead = len(shown) - len(shown.removeprefix("..."))
    whole = _escaped(source)
    starts = [i for i in range(len(source)) if (i > 0) == (lead > 0) and whole.startswith(body, offsets[i])
              and len(body) <= offsets[min(i + EXCERPT, len(source))] - offsets[i]]
    assert starts, (shown, source)
    return [(i, lead) for i in starts]


@pytest.mark.parametrize("bad", [pytest.param(b, id=b.id, marks=b.marks) for b in BAD])
def test_bad_input_is_reported_with_file_line_column(bad, tmp_path):
    main, where = _materialise(bad, tmp_path)
    run = run_cli("interpret", main)
    assert run.status == 2, run.err
    assert run.out == ""
    _assert_report(run.err, where, bad)


@pytest.mark.parametrize("bad", [pytest.param(b, id=b.id, marks=b.marks) for b in BAD
                                 if b.id in ("syntax-error", "sort-mismatch", "include-cycle", "empty-file")])
def test_bad_input_through_the_installed_command(bad, tmp_path):
    main, where = _materialise(bad, tmp_path)
    done = subprocess.run([str(TGOLC), "interpret", str(main)], capture_output=True, text=True, timeout=240)  # a hang
    assert done.returncode == 2
    assert "Traceback" not in done.stderr + done.stdout
    _assert_report(done.stderr, where, bad)


def test_check_command_reports_program_errors_the_same_way(tmp_path):
    bad = next(b for b in BAD if b.id == "wrong-arity")
    main, where = _materialise(bad, tmp_path)
    schedule = tmp_path / "s.json"
    schedule.write_text('{"format": "tgolc-schedule/1", "actions": []}', encoding="utf-8")
    run = run_cli("check", main, schedule)
    assert run.status == 2
    _assert_report(run.err, where, bad)


def test_at_least_fifteen_kinds_of_bad_input():
    assert len({b.id for b in BAD}) == len(BAD) >= 15


@pytest.mark.parametrize("command", ["interpret", "compile"])
def test_missing_program_file(tmp_path, command):
    run = run_cli(command, tmp_path / "absent.gol")
    assert run.status == 2
    # regression: it was reported as a "syntax error", though nothing was parsed
    assert run.err.startswith(f"tgolc: file error: no such file: {tmp_path / 'absent.gol'}"), run.err
    assert "Traceback" not in run.err


def test_deeply_nested_program_does_not_crash(tmp_path):
    path = tmp_path / "deep.gol"
    path.write_text("action a(t);\nmain { ?(" + "not " * 3000 + "true); a(1) }\n", encoding="utf-8")
    run = run_cli("interpret", path)
    assert run.status == 0, run.err  # within the nesting limit: it runs (regression: "nested too deeply")
    assert "Traceback" not in run.err and "internal error" not in run.err


def test_a_byte_order_mark_at_the_start_is_ignored(tmp_path):
    path = tmp_path / "bom.gol"
    path.write_bytes(b"\xef\xbb\xbfaction a(t);\nmain { a(1) }\n")
    run = run_cli("interpret", path)
    assert run.status == 0 and run.out.splitlines()[1].split() == ["1", "1", "a"], run


# ---------------------------------------------------------------------------------------------
# input safety (issue 10, item 12): programs may come from other people. `include` read any path and quoted
# it in errors (`include "/proc/self/environ";` printed the environment), read devices without end and
# blocked on FIFOs; terminal escapes in a program reached the terminal as they were.
SECRET = "API_KEY=sk-0123456789abcdef"


def _program(tmp_path: Path, include: str) -> Path:
    main = tmp_path / "p.gol"
    main.write_text(f'include "{include}";\naction a(t);\nmain {{ a(1) }}\n', encoding="utf-8")
    return main


@pytest.mark.parametrize("target", ["secret.env", "link.gol", "/etc/passwd", "/proc/self/environ"])
def test_include_takes_only_gol_programs_and_quotes_nothing_else(tmp_path, target):
    (tmp_path / "secret.env").write_text(SECRET + "\n", encoding="utf-8")
    (tmp_path / "link.gol").symlink_to(tmp_path / "secret.env")  # a .gol name, another file behind it
    run = run_cli("interpret", _program(tmp_path, target))
    assert run.status == 2
    assert run.err.startswith(f"{tmp_path / 'p.gol'}:1:1: syntax error: `include` takes .gol programs only"), run.err
    assert "sk-0123" not in run.err and "PATH=" not in run.err and "root:" not in run.err


def _subprocess(*argv) -> subprocess.CompletedProcess:
    """The installed command with 2 GiB of address space: a device read without end fails the test, not
    the machine; the timeout only catches a hang (a FIFO that blocks), never a slow machine."""
    def limit():
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))
    return subprocess.run([str(TGOLC), *map(str, argv)], capture_output=True, text=True, timeout=120, preexec_fn=limit)


@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
def test_only_regular_files_are_read(tmp_path, kind):
    special = tmp_path / "special.gol"
    if kind == "fifo":
        os.mkfifo(special)
    elif kind == "device":
        special.symlink_to("/dev/zero")
    else:
        special.mkdir()
    what = {"fifo": "a FIFO (named pipe), not a regular file", "device": "a device, not a regular file",
            "directory": "is a directory"}[kind]
    included = _subprocess("interpret", _program(tmp_path, "special.gol"))
    refusal = "takes .gol programs only" if kind == "device" else what  # behind the link: /dev/zero, not a .gol
    error = "syntax error" if kind == "device" else "file error"  # the include's rule; the file itself unreadable
    assert included.returncode == 2 and included.stderr.startswith(f"{tmp_path / 'p.gol'}:1:1: {error}: ")
    assert refusal in included.stderr.splitlines()[0], included.stderr
    direct = _subprocess("interpret", special)
    assert direct.returncode == 2 and what in direct.stderr and "Traceback" not in direct.stderr, direct.stderr


def test_a_program_larger_than_the_limit_is_refused_unread(tmp_path):
    big = tmp_path / "big.gol"
    with open(big, "wb") as fh:  # sparse: no disk used
        fh.truncate(MAX_PROGRAM_BYTES + 1)
    run = run_cli("interpret", _program(tmp_path, "big.gol"))
    assert run.status == 2 and "it is larger than 16 MiB" in run.err.splitlines()[0], run.err
    assert "at most 16 MiB" in run.err


@pytest.mark.parametrize("text, escape", [
    ("action a(t);\nmain { a(1) \x1b]0;owned\x07\x1b[2J }\n", "\\x1b]0;owned\\x07\\x1b[2J"),  # a title, a clear
    ("action a(t);\nmain { a(1) } $ % \u202eevil\n", "\\u202eevil"),  # a bidirectional override in a comment
])
def test_terminal_escapes_in_a_program_are_shown_escaped(tmp_path, text, escape):
    path = tmp_path / "esc.gol"
    path.write_text(text, encoding="utf-8")
    run = run_cli("interpret", path)
    assert run.status == 2 and escape in run.err.splitlines()[1], run.err
    assert not any(ch in run.err for ch in "\x1b\x07\u202e"), run.err


def test_a_long_line_is_quoted_around_the_error_only(tmp_path):
    path = tmp_path / "long.gol"
    path.write_text("action a(t);\nmain { a(1) }" + " " * 200000 + "$ main\n", encoding="utf-8")
    run = run_cli("interpret", path)
    assert run.status == 2 and run.err.startswith(f"{path}:2:200014: syntax error: unexpected character '$'"), run.err[:200]
    line, caret = run.err.splitlines()[1:3]
    assert len(line) <= 4 + 3 + 100 + 3 and line.startswith("    ...") and line.endswith("$ main")
    assert caret.index("^") == line.index("$")


@pytest.mark.parametrize("data, message", [
    (b"action a(t);\nmain { a(1) }\n" + b"\x00secret0123456789 secret0123456789 secret0123456789", "contains a NUL byte"),
    (b"action a(t);\nmain { a(1) }\n" + b"secret0123456789 secret0123456789 \xff secret0123456789", "not UTF-8 text"),
])
def test_a_file_that_is_not_text_is_quoted_in_a_short_excerpt(tmp_path, data, message):
    path = tmp_path / "binary.gol"
    path.write_bytes(data)
    run = run_cli("interpret", path)
    assert run.status == 2 and message in run.err.splitlines()[0], run.err
    line = run.err.splitlines()[1]
    assert len(line) <= 4 + 3 + 20 * 4 + 3, line  # at most 20 characters, each at most an escape of 4
    assert run.err.count("secret") <= 1
