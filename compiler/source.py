"""Source files and spans: where every construct came from, and how to show it to a user."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class SourceFile:
    """The text of one .gol file, kept so that errors can quote it."""

    path: str
    text: str

    @staticmethod
    def read(path: str | Path) -> SourceFile:
        data = Path(path).read_bytes()
        return SourceFile(str(path), data.decode("utf-8", errors="strict"))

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
        return f"{self.file.path}:{self.line}:{self.column}"

    def excerpt(self) -> str:
        """The source line and a caret line under the span's first line."""
        text = self.file.line(self.line)
        width = (self.end_column - self.column) if self.end_line == self.line else len(text) - self.column + 1
        width = max(1, width)
        lead = "".join(ch if ch == "\t" else " " for ch in text[: self.column - 1])
        return f"    {text}\n    {lead}{'^' * width}"


def span_of(file: SourceFile, meta) -> Span:
    """The span of a lark tree node or token."""
    line = getattr(meta, "line", None)
    if line is None:
        return Span(file, 1, 1, 1, 1)
    return Span(file, meta.line, meta.column, getattr(meta, "end_line", meta.line) or meta.line,
                getattr(meta, "end_column", meta.column + 1) or meta.column + 1)
