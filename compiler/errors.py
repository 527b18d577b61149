"""One exception root, one subclass per phase. Errors are values with places: fields, not strings."""
from __future__ import annotations

from dataclasses import dataclass, field

from tgolc.compiler.source import Span


@dataclass
class TgolcError(Exception):
    """Root of every error tgolc reports to a user."""

    message: str
    span: Span | None = None
    hint: str | None = None
    notes: list[str] = field(default_factory=list)

    exit_status = 2  # bad input or usage

    def __post_init__(self) -> None:
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.render()

    def render(self) -> str:
        head = f"{self.span.location}: {self.kind}: {self.message}" if self.span else f"tgolc: {self.kind}: {self.message}"
        parts = [head]
        if self.span:
            parts.append(self.span.excerpt())
        parts.extend(f"    note: {n}" for n in self.notes)
        if self.hint:
            parts.append(f"    hint: {self.hint}")
        return "\n".join(parts)

    kind = "error"


class ParseError(TgolcError):
    """The text is not in the .gol grammar (or cannot be read)."""

    kind = "syntax error"


class SourceFileError(TgolcError):
    """A program file that cannot be read: missing, a directory, not a regular file, too large. Not a
    syntax error (nothing was parsed); at the `include` that names it, if one does."""

    kind = "file error"


class ResolveError(TgolcError):
    """Names, arities, sorts and linearity: the program does not mean anything."""

    kind = "error"


class UsageError(TgolcError):
    """Bad command-line arguments or files given to the tool."""

    kind = "usage"


class ScheduleFormatError(TgolcError):
    """A schedule file that is not a tgolc-schedule/1 document."""

    kind = "schedule error"


class ExecutionError(TgolcError):
    """The domain's axioms contradict themselves while a program runs (e.g. two values for one fluent)."""

    kind = "error"


class LimitError(TgolcError):
    """A program in the language that passes one of tgolc's stated limits (docs/language.md §2.5)."""

    kind = "error"


class CompileError(TgolcError):
    """A construct the MILP backend cannot encode, refused before solving."""

    kind = "unsupported"


class SolverError(TgolcError):
    """The MILP solver failed in a way that is not a status (not installed, crashed)."""

    kind = "solver error"
    exit_status = 1


class InternalError(TgolcError):
    """A bug in tgolc: the compiler and the reference semantics disagree."""

    kind = "internal error"
    exit_status = 1


class OutputError(TgolcError):
    """A file tgolc was asked to write cannot be written there: a missing directory, no permission,
    an existing file without --force. Refused before any work where it can be seen in advance."""

    kind = "output error"


class ResourceError(TgolcError):
    """The machine ran out of something tgolc needs (memory, disk space): not a bug, not bad input."""

    kind = "out of resources"
    exit_status = 1


@dataclass
class TimeLimitReached(TgolcError):
    """`--time-limit` ran out during a phase (compiler/deadline.py). compile_model turns it into the
    status `unknown` with this message; a command that does not catch it reports it, exit status 1."""

    phase: str = ""
    seconds: float | None = None

    kind = "time limit"
    exit_status = 1


class MonitorError(TgolcError):
    """A schedule the monitor cannot start from, or an observation line it cannot read."""

    kind = "monitor error"


class TimesError(TgolcError):
    """Times that cannot be chosen as asked (e.g. the latest time of an unbounded action)."""

    kind = "error"
