"""Source files and spans: where every construct came from, and how to show it to a user.

Every file tgolc reads from a user (programs and what they include, schedules) goes through
`read_file`: regular files only, never more than a stated number of bytes. Every piece of a user's
file shown in an error goes through `shown`: control characters and terminal escapes are written
as escapes (`\x1b`), and `Span.excerpt` shows at most `EXCERPT_WIDTH` characters of a line
(`BINARY_EXCERPT_WIDTH` of a file that is not text).
"""
from __future__ import annotations

import errno
import os
import stat
import unicodedata
from dataclasses import dataclass
from pathlib import Path

EXCERPT_WIDTH = 100  # characters of a source line shown in an error; a longer line is cut around the span
BINARY_EXCERPT_WIDTH = 20  # the same for a file that is not text (a NUL byte, not UTF-8): it may be anything


def read_file(path: str | Path, limit: int) -> bytes:
    """The bytes of a regular file of at most `limit` bytes. Anything else is an `OSError` whose
    `strerror` says why: a missing file (FileNotFoundError), a directory (IsADirectoryError), a
    device, FIFO or socket (never opened for reading, so /dev/zero cannot run on and a FIFO cannot
    block), or a file that is larger (checked while reading too: /proc files state a size of 0)."""
    kind = _kind(os.stat(path).st_mode)
    if kind is not None:
        raise OSError(errno.EINVAL, f"it is {kind}, not a regular file", str(path))
    # O_NONBLOCK: should the path have become a FIFO since the stat, opening it does not wait for a writer
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        kind = _kind(os.fstat(fd).st_mode)
        if kind is not None:
            raise OSError(errno.EINVAL, f"it is {kind}, not a regular file", str(path))
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:
        raise OSError(errno.EFBIG, f"it is larger than {_bytes(limit)}", str(path))
    return b"".join(chunks)


def _kind(mode: int) -> str | None:
    """None for a regular file, else what the file is."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "it is a directory")
    for test, kind in ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def _bytes(n: int) -> str:
    return f"{n // 2**20} MiB" if n % 2**20 == 0 else f"{n} bytes"


def shown(text: str) -> str:
    """A user's text as it may be printed to a terminal: control characters (C0, DEL, C1, so every
    terminal escape sequence), format characters (bidirectional overrides, zero-width ones) and line
    and paragraph separators as Python escapes; tabs stay (excerpts align carets under them)."""
    return "".join(_shown_char(ch) for ch in text)


def _shown_char(ch: str) -> str:
    if ch == "\t" or ch.isprintable() and unicodedata.category(ch) not in ("Cf", "Zl", "Zp"):
        return ch
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


@dataclass(frozen=True)
class SourceFile:
    """The text of one .gol file, kept so that errors can quote it (read by compiler/frontend/parser.py
    `read_source`, through `read_file`)."""

    path: str
    text: str
    excerpt_width: int = EXCERPT_WIDTH  # at most this many characters of a line in an error, 2/5 before the span

    def lines(self) -> list[str]:
        """Lines as the parser counts them: split at newlines only (not at form feeds, U+2028, ...)."""
        return [l.rstrip("\r") for l in self.text.split("\n")]

    def line(self, number: int) -> str:
        lines = self.lines()
        return lines[number - 1] if 0 < number <= len(lines) else ""

    def end(self) -> Span:
        """The position just after the last character (for errors at the end of the file)."""
        lines = self.lines()
        return Span(self, len(lines), len(lines[-1]) + 1, len(lines), len(lines[-1]) + 2)

    def beginning(self) -> Span:
        return Span(self, 1, 1, 1, 2)


@dataclass(frozen=True)
class Span:
    """A place in a source file: 1-based line and column, end exclusive."""

    file: SourceFile
    line: int
    column: int
    end_line: int
    end_column: int

    def __repr__(self) -> str:  # spans are noise in AST dumps
        return f"{Path(self.file.path).name}:{self.line}:{self.column}"

    @property
    def location(self) -> str:
        return f"{shown(self.file.path)}:{self.line}:{self.column}"

    def excerpt(self) -> str:
        """The source line and a caret line under the span's first line; control characters escaped
        (`shown`), and a long line cut to the file's `excerpt_width` characters around the span, marked `...`."""
        text = self.file.line(self.line)
        start = self.column - 1
        width = (self.end_column - self.column) if self.end_line == self.line else len(text) - start
        width = max(1, width)
        most = self.file.excerpt_width
        first = 0 if len(text) <= most else max(0, min(start - most * 2 // 5, len(text) - most))
        last = min(len(text), first + most)
        before, inside = text[first:start], text[start:min(start + width, last)]
        mark_left, mark_right = ("..." if first > 0 else ""), ("..." if last < len(text) else "")
        lead = " " * len(mark_left) + "".join(ch if ch == "\t" else " " * len(shown(ch)) for ch in before)
        carets = "^" * max(1, len(shown(inside)))
        return f"    {mark_left}{shown(text[first:last])}{mark_right}\n    {lead}{carets}"


def span_of(file: SourceFile, meta) -> Span:
    """The span of a lark tree node or token."""
    line = getattr(meta, "line", None)
    if line is None:
        return Span(file, 1, 1, 1, 1)
    return Span(file, meta.line, meta.column, getattr(meta, "end_line", meta.line) or meta.line,
                getattr(meta, "end_column", meta.column + 1) or meta.column + 1)
