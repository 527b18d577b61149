"""Text to surface AST: lark (LALR) for the grammar in grammar.lark, includes followed here.

In: a path or a string. Out: a flat tuple of declarations from the file and everything it includes.
"""
from __future__ import annotations

import errno
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import lark
from lark import Lark, Transformer, v_args
from tgolc.compiler.errors import LimitError, ParseError
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.keywords import KEYWORDS
from tgolc.compiler.semantics.limits import MAX_NESTING, MAX_PROGRAM_BYTES
from tgolc.compiler.source import BINARY_EXCERPT_WIDTH, SourceFile, Span, read_file, shown, span_of

_READABLE = {
    "SEMICOLON": "';'", "COMMA": "','", "LPAR": "'('", "RPAR": "')'", "LBRACE": "'{'", "RBRACE": "'}'",
    "LSQB": "'['", "RSQB": "']'", "NAME": "a name", "NUMBER": "a number", "STRING": "a string",
    "CMP": "a comparison", "EQ": "'='", "ADDOP": "'+' or '-'", "MULOP": "'*' or '/'", "EQUAL": "'='", "COLON": "':'",
    "VBAR": "'|'", "_IFF_ARROW": "'<=>'", "_IMPLIES_ARROW": "'=>'", "STAR": "'*'", "QMARK": "'?'", "MINUS": "'-'", "$END": "end of file",
}


# words the grammar itself uses: never a name (number, real, time, now, true, false are names it gives meaning)
GRAMMAR_KEYWORDS = frozenset(
    "include sort relation function fluent action proc endproc main initially minimize maximize poss after when "
    "if then else endif while do endwhile pi nil some all not and or implies iff".split())


class _KeywordAsName(Exception):
    def __init__(self, token):
        self.token = token


def _check_name(token):
    if str(token) in GRAMMAR_KEYWORDS:
        raise _KeywordAsName(token)
    return token


@lru_cache(maxsize=1)
def _lark() -> Lark:
    grammar = (Path(__file__).parent / "grammar.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", propagate_positions=True, maybe_placeholders=False,
                lexer_callbacks={"NAME": _check_name})


def _readable(terminal: str) -> str:
    if terminal in _READABLE:
        return _READABLE[terminal]
    return f"'{terminal.lower()}'" if terminal.isupper() else terminal


def _expected(names) -> str:
    shown = sorted({_readable(n) for n in names if not n.startswith("__")})
    return ", ".join(shown[:12]) + (", ..." if len(shown) > 12 else "")


@v_args(meta=True, inline=True)
class _ToAst(Transformer):
    def __init__(self, file: SourceFile):
        super().__init__()
        self.file = file

    def _s(self, meta) -> Span:
        return span_of(self.file, meta)

    def _declared(self, tok) -> str:
        """A name being declared: keywords are refused here, where the user wrote them."""
        name = str(tok)
        if name in KEYWORDS:
            span = Span(self.file, tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + len(name))
            raise ParseError(f"`{name}` is a keyword and cannot be declared", span, hint="choose another name")
        return name

    # -- declarations
    def start(self, meta, *items):
        return tuple(items)

    def include(self, meta, path):
        return ast.Include(self._s(meta), str(path)[1:-1])

    def sort_decl(self, meta, name, *elems):
        return ast.SortDecl(self._s(meta), self._declared(name), tuple(_syntax_free(elems)))

    def sort_const(self, meta, name):
        return ast.SortElem(self._s(meta), self._declared(name), None)

    def sort_ctor(self, meta, name, *sorts):
        return ast.SortElem(self._s(meta), self._declared(name), tuple(str(s) for s in sorts))

    def sort_list(self, meta, *names):
        return tuple(str(n) for n in names)

    def relation_decl(self, meta, name, sorts=()):
        return ast.RelationDecl(self._s(meta), self._declared(name), sorts)

    def function_decl(self, meta, name, *rest):
        sorts, result = (rest[0], rest[1]) if len(rest) == 2 else ((), rest[0])
        return ast.FunctionDecl(self._s(meta), self._declared(name), sorts, str(result))

    def fact(self, meta, name, *rest):
        args = next((r for r in rest if isinstance(r, tuple)), ())
        value = next((r[1] for r in rest if isinstance(r, list) and r[0] == "value"), None)
        cond = next((r[1] for r in rest if isinstance(r, list) and r[0] == "cond"), None)
        return ast.Fact(self._s(meta), str(name), args, value, cond)

    def fact_value(self, meta, eq, expr):
        return ["value", expr]

    def fact_cond(self, meta, expr):
        return ["cond", expr]

    def fluent_decl(self, meta, name, *rest):
        params: tuple = ()
        sort = None
        items = []
        for part in rest:
            if isinstance(part, tuple) and all(isinstance(p, ast.Param) for p in part):
                params = part
            elif isinstance(part, lark.Token):
                sort = str(part)
            else:
                items.append(part)
        initially = None
        effects = []
        for item in items:
            if isinstance(item, ast.Effect):
                effects.append(item)
            else:
                initially = item[1]
        return ast.FluentDecl(self._s(meta), self._declared(name), params, sort, initially, tuple(effects))

    def fluent_initially(self, meta, expr):
        return ("initially", expr)

    def _effect(self, meta, kind, value, call, when=None):
        return ast.Effect(self._s(meta), kind, value, call, when)

    def effect_true(self, meta, call, when=None):
        return self._effect(meta, "true", None, call, when)

    def effect_false(self, meta, call, when=None):
        return self._effect(meta, "false", None, call, when)

    def effect_value(self, meta, eq, value, call, when=None):
        return self._effect(meta, "value", value, call, when)

    def initially_decl(self, meta, name, *rest):
        rest = tuple(_syntax_free(rest))
        args, rest = (rest[0], rest[1:]) if rest and isinstance(rest[0], tuple) else ((), rest)
        return ast.InitiallyDecl(self._s(meta), str(name), args, rest[0] if rest else None)

    def action_decl(self, meta, name, params, poss=None):
        return ast.ActionDecl(self._s(meta), self._declared(name), params, poss)

    def proc_decl(self, meta, name, *rest):
        params, body = (rest[0], rest[1]) if len(rest) == 2 else ((), rest[0])
        return ast.ProcDecl(self._s(meta), self._declared(name), params, body)

    def main_decl(self, meta, body):
        return ast.MainDecl(self._s(meta), body)

    def minimize(self, meta, expr):
        return ast.ObjectiveDecl(self._s(meta), "minimize", expr)

    def maximize(self, meta, expr):
        return ast.ObjectiveDecl(self._s(meta), "maximize", expr)

    def params(self, meta, *ps):
        return tuple(ps)

    def param(self, meta, name, sort=None):
        return ast.Param(self._s(meta), str(name), str(sort) if sort is not None else None)

    # -- programs
    def choice(self, meta, *items):
        return ast.Choice(self._s(meta), tuple(items))

    def seq(self, meta, *items):
        return items[0] if len(items) == 1 else ast.Seq(self._s(meta), tuple(items))

    def star(self, meta, body, op):
        # `*` is one terminal for products and iteration (LALR merges the states after an argument list)
        if str(op) != "*":
            raise ParseError(f"unexpected {str(op)!r}", Span(self.file, op.line, op.column, op.line, op.column + 1),
                             hint="`*` after a statement repeats it; `/` divides terms only")
        return ast.Star(self._s(meta), body)

    def test(self, meta, cond):
        return ast.Test(self._s(meta), cond)

    def if_(self, meta, cond, then, orelse=None):
        return ast.If(self._s(meta), cond, then, orelse)

    def while_(self, meta, cond, body):
        return ast.While(self._s(meta), cond, body)

    def pi(self, meta, *rest):
        return ast.Pi(self._s(meta), tuple(rest[:-1]), rest[-1])

    def call(self, meta, name, args=()):
        return ast.Call(self._s(meta), str(name), args)

    def nil(self, meta):
        return ast.Nil(self._s(meta))

    # -- expressions
    def args(self, meta, *exprs):
        return tuple(exprs)

    def number(self, meta, tok):
        if len(tok) > 400:
            raise ParseError(f"a number of {len(tok)} digits is too long", self._s(meta), hint="at most 400 digits")
        return ast.Num(self._s(meta), Fraction(str(tok)))

    def app(self, meta, name, args=None):
        return ast.App(self._s(meta), str(name), args)

    def not_(self, meta, arg):
        return ast.Not(self._s(meta), arg)

    def conj(self, meta, *args):
        return ast.And(self._s(meta), tuple(args))

    def disj(self, meta, *args):
        return ast.Or(self._s(meta), tuple(args))

    def implies(self, meta, left, right):
        return ast.Implies(self._s(meta), left, right)

    def iff(self, meta, left, right):
        return ast.Iff(self._s(meta), left, right)

    def some(self, meta, *rest):
        return ast.Quant(self._s(meta), "some", tuple(rest[:-1]), rest[-1])

    def all(self, meta, *rest):
        return ast.Quant(self._s(meta), "all", tuple(rest[:-1]), rest[-1])

    def comparison(self, meta, *parts):
        ops = tuple(_NORMALISE.get(str(p), str(p)) for p in parts[1::2])
        return ast.Compare(self._s(meta), ops, tuple(parts[0::2]))

    def sum(self, meta, *parts):
        return self._fold(parts)

    def product(self, meta, *parts):
        return self._fold(parts)

    def _fold(self, parts):
        node = parts[0]
        for op, right in zip(parts[1::2], parts[2::2]):
            span = Span(self.file, node.span.line, node.span.column, right.span.end_line, right.span.end_column)
            node = ast.Arith(span, str(op), node, right)
        return node

    def negate(self, meta, arg):
        return ast.Negate(self._s(meta), arg)


def _syntax_free(items):
    """Drop the `=` tokens that are punctuation, not operators."""
    return [i for i in items if not (isinstance(i, lark.Token) and i.type == "EQ")]


_NORMALISE = {"≤": "<=", "≥": ">=", "≠": "!="}


def parse_text(file: SourceFile) -> tuple[ast.Decl, ...]:
    """Parse one file's text (no includes followed)."""
    try:
        tree = _lark().parse(file.text)
    except _KeywordAsName as e:
        tok = e.token
        span = Span(file, tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + len(tok))
        raise ParseError(f"`{tok}` is a keyword and cannot be used as a name", span, hint="choose another name") from None
    except lark.exceptions.UnexpectedCharacters as e:
        span = Span(file, e.line, e.column, e.line, e.column + 1)
        char = file.text[e.pos_in_stream] if e.pos_in_stream < len(file.text) else "?"
        raise ParseError(f"unexpected character {char!r}", span,
                         hint=f"expected {_expected(e.allowed)}" if e.allowed else None) from None
    except lark.exceptions.UnexpectedEOF as e:
        raise ParseError("unexpected end of file", file.end(), hint=f"expected {_expected(e.expected)}") from None
    except lark.exceptions.UnexpectedToken as e:
        tok = e.token
        if tok.type == "$END":
            raise ParseError("unexpected end of file", file.end(), hint=f"expected {_expected(e.expected)}") from None
        span = Span(file, tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + len(tok))
        raise ParseError(f"unexpected {str(tok)!r}", span, hint=f"expected {_expected(e.expected)}") from None
    _check_nesting(tree, file)
    try:
        return _ToAst(file).transform(tree)
    except lark.exceptions.VisitError as e:
        raise e.orig_exc from None


def _check_nesting(tree: lark.Tree, file: SourceFile) -> None:
    """Refuse, at the place where it passes MAX_NESTING, a parse tree nested deeper than that
    (iteratively: the tree may be far deeper than Python's recursion limit)."""
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if not isinstance(node, lark.Tree):
            continue
        if node.data == "product":  # `f1 * f2 * ... * fn` is n - 1 products nested (the last outermost)
            operators = node.children[1::2]
            if depth + len(operators) > MAX_NESTING:
                _too_deep(file, operators[depth + len(operators) - MAX_NESTING - 1])
            depth += len(operators)
        elif node.data != "sum":  # a sum is not nested (compiler/semantics/limits.py)
            depth += 1
            if depth > MAX_NESTING:
                _too_deep(file, node.meta)
        stack.extend((child, depth) for child in reversed(node.children))


def _too_deep(file: SourceFile, where) -> None:
    raise LimitError(f"the program is nested more than {MAX_NESTING} levels deep here", span_of(file, where),
                     hint="split it into procedures or smaller formulas (docs/language.md, section 2.5)")


BOM = "\ufeff"  # a UTF-8 byte order mark, which some editors put at the start of a file: ignored


def _without_bom(file: SourceFile) -> SourceFile:
    return SourceFile(file.path, file.text[len(BOM):]) if file.text.startswith(BOM) else file


def read_source(path: str | Path, span: Span | None = None) -> SourceFile:
    """A program file as text: a regular file of at most MAX_PROGRAM_BYTES, in UTF-8, without NUL
    bytes. Errors are at `span` (the `include`) or, for the text itself, at the first bad byte; a file
    that is not text is quoted in an excerpt of at most BINARY_EXCERPT_WIDTH characters."""
    try:
        data = read_file(path, MAX_PROGRAM_BYTES)
    except FileNotFoundError:
        raise ParseError(f"no such file: {shown(str(path))}", span) from None
    except IsADirectoryError:
        raise ParseError(f"{shown(str(path))} is a directory, not a .gol file", span) from None
    except OSError as e:
        raise ParseError(f"cannot read {shown(str(path))}: {e.strerror}", span,
                         hint=_SIZE_HINT if e.errno == errno.EFBIG else None) from None
    try:
        text = data.decode("utf-8", errors="strict")
    except UnicodeDecodeError as e:
        raise _not_text(path, data, e.start, f"the file is not UTF-8 text: byte 0x{data[e.start]:02x} cannot be decoded",
                        "save the file as UTF-8") from None
    if "\0" in text:
        raise _not_text(path, data, data.index(b"\0"), "the file is not a .gol program: it contains a NUL byte",
                        "a .gol program is text; is this the right file?")
    return _without_bom(SourceFile(str(path), text))


_SIZE_HINT = f"tgolc reads programs of at most {MAX_PROGRAM_BYTES // 2**20} MiB (docs/language.md, section 2.5)"


def _not_text(path: str | Path, data: bytes, at: int, message: str, hint: str) -> ParseError:
    """An error at byte `at` of a file that is not UTF-8 text, quoted in a short excerpt."""
    line = data[:at].count(b"\n") + 1
    before = data[data.rfind(b"\n", 0, at) + 1: at].decode("utf-8", errors="replace")
    column = len(before.removeprefix(BOM)) + 1  # in characters, as the excerpt shows the line
    text = _without_bom(SourceFile(str(path), data.decode("utf-8", errors="replace"))).text
    quoted = SourceFile(str(path), text, excerpt_width=BINARY_EXCERPT_WIDTH)
    return ParseError(message, Span(quoted, line, column, line, column + 1), hint=hint)


PROGRAM_SUFFIX = ".gol"


def _included(directory: Path, decl: ast.Include) -> Path:
    """The file an `include` names, relative to `directory`: a .gol program, by its name and, after
    symbolic links, by its target's, so that a program cannot make tgolc read and quote other files
    (`include "/etc/passwd";`). A directory is left to `read_source`, which says what it is."""
    target = (directory / decl.path).resolve()
    if not target.is_dir() and (Path(decl.path).suffix, target.suffix) != (PROGRAM_SUFFIX, PROGRAM_SUFFIX):
        raise ParseError(f"`include` takes .gol programs only, not {shown(decl.path)}", decl.span,
                         hint="include a file whose name ends in .gol")
    return target


def parse_file(path: str | Path) -> tuple[ast.Decl, ...]:
    """Parse a file and, depth first in order, every file it includes (each at most once)."""
    seen: set[Path] = set()
    out: list[ast.Decl] = []

    def visit(file: SourceFile, stack: tuple[Path, ...]) -> None:
        for decl in parse_text(file):
            if not isinstance(decl, ast.Include):
                out.append(decl)
                continue
            target = _included(Path(file.path).parent, decl)
            if target in stack:
                raise ParseError(f"include cycle: {shown(decl.path)} includes itself", decl.span)
            if target in seen:
                continue
            seen.add(target)
            visit(read_source(target, decl.span), stack + (target,))

    root = read_source(path)
    seen.add(Path(path).resolve())
    visit(root, (Path(path).resolve(),))
    return tuple(out)


def parse_string(text: str, name: str = "<string>") -> tuple[ast.Decl, ...]:
    """Parse a program given as text; includes are resolved relative to the current directory."""
    file = SourceFile(name, text.removeprefix(BOM))
    out: list[ast.Decl] = []
    for decl in parse_text(file):
        if isinstance(decl, ast.Include):
            out.extend(parse_file(_included(Path("."), decl)))
        else:
            out.append(decl)
    return tuple(out)
