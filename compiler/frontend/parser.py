"""Text to surface AST: lark (LALR) for the grammar in grammar.lark, includes followed here.

In: a path or a string. Out: a flat tuple of declarations from the file and everything it includes.
"""
from __future__ import annotations

import errno
import hashlib
import os
import pickle
import re
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import lark
from lark import Lark, Transformer, v_args
from tgolc.compiler.errors import LimitError, ParseError, SourceFileError
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.keywords import KEYWORDS
from tgolc.compiler.semantics.limits import MAX_NESTING, MAX_PROGRAM_BYTES
from tgolc.compiler.source import BINARY_EXCERPT_WIDTH, SourceFile, Span, read_file, shown, span_of

_READABLE = {
    "SEMICOLON": "';'", "COMMA": "','", "LPAR": "'('", "RPAR": "')'", "LBRACE": "'{'", "RBRACE": "'}'",
    "LSQB": "'['", "RSQB": "']'", "NAME": "a name", "NUMBER": "a number", "STRING": "a string",
    "CMP": "a comparison", "EQ": "'='", "ADDOP": "'+' or '-'", "MULOP": "'*' or '/'", "EQUAL": "'='", "COLON": "':'",
    "VBAR": "'|'", "_IFF_ARROW": "'<=>'", "_IMPLIES_ARROW": "'=>'", "STAR": "'*'", "QMARK": "'?'", "_PCONC": "'>>'", "_CONC": "'||'", "_CONC_STAR": "'||*'", "_ARROW": "'->'",
    "_LANGLE": "'<'", "MINUS": "'-'", "$END": "end of file",
}


# words the grammar itself uses: never a name (number, real, time, now, true, false are names it gives meaning)
GRAMMAR_KEYWORDS = frozenset(
    "include sort relation function fluent action exogenous proc endproc main initially minimize maximize poss after "
    "when if then else endif while do endwhile pi nil prioritized_interrupts some all not and or implies iff".split())


_ROW_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*'*")  # the name a FACT_ROWS token starts with
# the parts of a FACT_ROWS token that matter: a name or a number (group 1), a parenthesis (group 2),
# the `;` that ends a row (group 3), a newline (no group); whitespace, `,` and `=` are skipped
_ROWS_PIECE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*'*|\d+(?:\.\d+)?)|([()])|(;)|\n")


class _KeywordAsName(Exception):
    def __init__(self, token):
        self.token = token


def _check_name(token):
    if str(token) in GRAMMAR_KEYWORDS:
        raise _KeywordAsName(token)
    return token


GRAMMAR = Path(__file__).parent / "grammar.lark"
TABLES = Path(__file__).parent / "grammar_tables.py"
_OPTIONS = {"parser": "lalr", "propagate_positions": True, "maybe_placeholders": False}


@lru_cache(maxsize=1)
def _lark() -> Lark:
    """The parser. Building lark's LALR tables for grammar.lark takes most of a second, so they are
    stored in grammar_tables.py (written by `python -m tgolc.compiler.frontend.parser`) and loaded
    from there when they were made from this grammar text by this lark version; otherwise (a
    changed grammar, another lark) the parser is built from grammar.lark, as fast as lark allows.
    Nothing is written at run time."""
    text = GRAMMAR.read_text(encoding="utf-8")
    callbacks = {"NAME": _check_name}
    from tgolc.compiler.frontend import grammar_tables as tables
    if tables.GRAMMAR_SHA256 == _digest(text) and tables.LARK_VERSION == lark.__version__:
        return Lark._load_from_dict(tables.DATA, tables.MEMO, lexer_callbacks=callbacks,
                                    propagate_positions=_OPTIONS["propagate_positions"])
    return Lark(text, **_OPTIONS, lexer_callbacks=callbacks)


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def tables_source() -> str:
    """The text of grammar_tables.py for the current grammar and lark version. The tables are one pickle
    (a bytes constant, which the module's compiled form loads as it is): unpickled in a few milliseconds,
    where the same data as Python literals took a tenth of a second to build at every start-up."""
    text = GRAMMAR.read_text(encoding="utf-8")
    data, memo = Lark(text, **_OPTIONS).memo_serialize([lark.lexer.TerminalDef, lark.grammar.Rule])
    blob = pickle.dumps((_in_order(data), _in_order(memo)), protocol=4)
    lines = "\n".join(f"    {blob[i:i + 80]!r}" for i in range(0, len(blob), 80))
    return (f'"""lark\'s LALR(1) tables for grammar.lark, as Lark.memo_serialize gives them, pickled: generated\n'
            f'by `python -m tgolc.compiler.frontend.parser`, which rewrites this file; do not edit it.\n'
            f'compiler/frontend/parser.py uses them only for the grammar text and lark version named here."""\n'
            f"# ruff: noqa\nimport pickle\n\n"
            f"GRAMMAR_SHA256 = {_digest(text)!r}\nLARK_VERSION = {lark.__version__!r}\n"
            f"DATA, MEMO = pickle.loads(\n{lines}\n)\n")


def _in_order(value):
    """The tables with every dict's keys sorted (by their repr), so that the file written is the same each time."""
    if isinstance(value, dict):
        return {k: _in_order(value[k]) for k in sorted(value, key=repr)}
    if isinstance(value, (list, tuple)):
        return type(value)(_in_order(v) for v in value)
    return value


def write_tables(path: Path = TABLES) -> None:
    """Rewrite grammar_tables.py (atomically: a temporary file in the same folder, then renamed)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(tables_source(), encoding="utf-8")
    os.replace(tmp, path)


def _readable(terminal: str) -> str:
    if terminal in _READABLE:
        return _READABLE[terminal]
    return f"'{terminal.lower()}'" if terminal.isupper() else terminal


def _expected(names) -> str:
    names = set(names)
    if names == {"CMP"}:  # only after the body of an interrupt: the comparison terminal is its closing '>'
        names = {"'>'"}
    shown = sorted({_readable(n) for n in names if not n.startswith("__") and n != "FACT_ROWS"})  # a NAME's fast path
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
        return tuple(d for item in items for d in (item if isinstance(item, list) else (item,)))  # rows: lists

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

    def fact_rows(self, meta, tok) -> list[ast.Fact]:
        """A FACT_ROWS token (grammar.lark): the Facts that `fact` makes of the same rows, each with
        its span and every name and number in it with its own (a row may be written over several lines)."""
        file, facts, numbers = self.file, [], {}  # numbers: text -> Fraction (tables repeat their values)
        line, shift = tok.line, tok.column  # the column of the token's character i is i + shift on this line
        name, start, args, value, in_args = None, (0, 0), [], None, False
        for m in _ROWS_PIECE.finditer(tok):
            word, paren, end = m.groups()
            i = m.start()
            if word is not None:
                column = i + shift
                if name is None:
                    name, start = word, (line, column)
                    continue
                span = Span(file, line, column, line, column + len(word))
                if word[0].isdigit():
                    if len(word) > 400:
                        raise ParseError(f"a number of {len(word)} digits is too long", span, hint="at most 400 digits")
                    number = numbers.get(word)
                    if number is None:
                        number = numbers[word] = _number(word)
                    term: ast.Expr = ast.Num(span, number)
                else:
                    term = ast.App(span, word, None)
                if in_args:
                    args.append(term)
                else:  # the one term after `=`
                    value = term
            elif paren is not None:
                in_args = paren == "("
            elif end is not None:
                facts.append(ast.Fact(Span(file, *start, line, i + shift + 1), name, tuple(args), value, None))
                name, args, value = None, [], None
            else:  # a newline: character i + 1 is in column 1 of the next line
                line, shift = line + 1, -i
        return facts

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

    def exogenous_action_decl(self, meta, name, params, poss=None):
        return ast.ActionDecl(self._s(meta), self._declared(name), params, poss, exogenous=True)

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

    def conc(self, meta, *items):
        return ast.Conc(self._s(meta), tuple(items))

    def pconc(self, meta, *items):
        return ast.PConc(self._s(meta), tuple(items))

    def conc_star(self, meta, body):
        return ast.ConcStar(self._s(meta), body)

    def interrupts(self, meta, *items):
        return ast.Interrupts(self._s(meta), tuple(items))

    def interrupt(self, meta, *parts):
        names, cond, body, close = parts[:-3], parts[-3], parts[-2], parts[-1]
        if str(close) != ">":
            raise ParseError(f"unexpected {str(close)!r}", Span(self.file, close.line, close.column, close.line,
                                                                 close.column + len(close)), hint="expected '>'")
        params = tuple(ast.Param(Span(self.file, n.line, n.column, n.end_line or n.line, n.end_column or n.column + len(n)),
                                 str(n), None) for n in names)
        return ast.Interrupt(self._s(meta), params, cond, body)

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
        return ast.Num(self._s(meta), _number(str(tok)))

    def poss(self, meta, call):
        return ast.Poss(self._s(meta), call)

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


def _number(text: str) -> Fraction:
    """A NUMBER's exact value (a whole number through int, which is much faster than parsing a Fraction)."""
    return Fraction(int(text)) if text.isdecimal() else Fraction(text)


def _syntax_free(items):
    """Drop the `=` tokens that are punctuation, not operators."""
    return [i for i in items if not (isinstance(i, lark.Token) and i.type == "EQ")]


_NORMALISE = {"≤": "<=", "≥": ">=", "≠": "!="}


def parse_text(file: SourceFile) -> tuple[ast.Decl, ...]:
    """Parse one file's text (no includes followed)."""
    return _parse_with(_lark(), file)


def _parse_with(parser: Lark, file: SourceFile) -> tuple[ast.Decl, ...]:
    try:
        tree = parser.parse(file.text)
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
        tok = _first_name(e.token) if e.token.type == "FACT_ROWS" else e.token
        if tok.type == "$END":
            raise ParseError("unexpected end of file", file.end(), hint=f"expected {_expected(e.expected)}") from None
        span = Span(file, tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + len(tok))
        if str(tok) in _CONNECTIVES and _in_top_level_initially(e):
            raise _initially_connective(tok, span) from None
        if str(tok) == "<" and "QMARK" in e.expected:  # where a statement may start
            raise ParseError("an interrupt `<cond -> body>` stands only inside `prioritized_interrupts { ... }`", span,
                             hint="write `prioritized_interrupts { <cond -> body>; ... }`") from None
        raise ParseError(f"unexpected {str(tok)!r}", span, hint=f"expected {_expected(e.expected)}") from None
    _check_nesting(tree, file)
    try:
        return _ToAst(file).transform(tree)
    except lark.exceptions.VisitError as e:
        raise e.orig_exc from None


# the connectives that may follow the fact of a top-level `initially` by mistake (as the user wrote them)
_CONNECTIVES = frozenset({"or", "∨", "and", "∧", "implies", "⊃", "=>", "iff", "≡", "<=>"})


def _in_top_level_initially(e: lark.exceptions.UnexpectedToken) -> bool:
    """Whether the parser stopped inside a top-level `initially F(args)` declaration (the values it
    has shifted are the items so far, then `initially`, the name, perhaps the arguments)."""
    parser = getattr(e, "interactive_parser", None)
    if parser is None:
        return False
    stack = [v for v in parser.parser_state.value_stack
             if not (isinstance(v, lark.Tree) and v.data.startswith("__start"))]
    return bool(stack) and isinstance(stack[0], lark.Token) and stack[0].type == "INITIALLY"


def _initially_connective(tok: lark.Token, span: Span) -> ParseError:
    """The error for `initially a or b;` (and `and`, `implies`, `iff`): the initial situation is a
    closed world, as in the paper, so it is a set of facts and a disjunction of them has no place."""
    if str(tok) in ("and", "∧"):
        return ParseError("`initially` gives one fact; a conjunction is several facts", span,
                          hint="write one `initially` declaration for each fact")
    return ParseError(f"`initially` gives facts, not `{tok}` of facts: the initial situation is a closed "
                      "world, as in Reiter's GOLOG (exactly the facts given hold, every other instance is "
                      "false), so it cannot leave open which one holds", span,
                      hint="state the facts that hold, or let the program choose, e.g. `main { (setA(0) | setB(0)); ... }`")


def _first_name(tok: lark.Token) -> lark.Token:
    """The leading name of a FACT_ROWS token, as a NAME token. Rows where no item may start are not
    taken (their terminal is not expected there), except by the lexer lark runs on such an error to
    name the unexpected token: the error names what the lexer without the fast path would find."""
    name = _ROW_NAME.match(str(tok)).group()
    return lark.Token("NAME", name, tok.start_pos, tok.line, tok.column, tok.line, tok.column + len(name))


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
        raise SourceFileError(f"no such file: {shown(str(path))}", span) from None
    except IsADirectoryError:
        raise SourceFileError(f"{shown(str(path))} is a directory, not a .gol file", span) from None
    except OSError as e:
        raise SourceFileError(f"cannot read {shown(str(path))}: {e.strerror}", span,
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


if __name__ == "__main__":
    write_tables()
    print(f"wrote {TABLES}")
