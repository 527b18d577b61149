"""One deadline for a whole command: `--time-limit S` is "seconds for the whole compile and solve",
so every phase (grounding, chains, time-bound LPs, encoding, solving, re-timing, checking) is given
the same `Deadline` and checks it at cheap points (once per loop iteration), stopping with
`TimeLimitReached(phase)`; the solver is given what is left."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from tgolc.compiler.errors import TimeLimitReached, UsageError


@dataclass(frozen=True)
class Deadline:
    seconds: float | None = None  # the limit as the user gave it (None: no limit)
    at: float | None = None  # the point on time.monotonic()'s clock where it runs out

    @classmethod
    def after(cls, seconds: float | None) -> Deadline:
        """A deadline `seconds` from now; no deadline for None."""
        if seconds is None:
            return cls()
        if not math.isfinite(seconds) or seconds <= 0:
            raise UsageError(f"a time limit of {seconds} s: it must be a finite number of seconds above 0",
                             hint="leave the time limit out for no limit")
        return cls(float(seconds), time.monotonic() + float(seconds))

    def left(self) -> float | None:
        """Seconds left (negative once it has run out); None without a limit."""
        return None if self.at is None else self.at - time.monotonic()

    def expired(self) -> bool:
        return self.at is not None and time.monotonic() >= self.at

    def check(self, phase: str) -> None:
        """Raise TimeLimitReached if the deadline has passed; `phase` says what was running
        ("grounding", "encoding", ...)."""
        if self.expired():
            raise self.reached(phase)

    def rest(self, phase: str) -> float | None:
        """The seconds left for what comes next (above 0; None without a limit), read once: a
        check followed by a second reading of the clock could hand a solver 0 or less."""
        left = self.left()
        if left is not None and left <= 0:
            raise self.reached(phase)
        return left

    def reached(self, phase: str) -> TimeLimitReached:
        return TimeLimitReached(f"the time limit of {self.seconds:g} s ran out while {phase}", phase=phase,
                                seconds=self.seconds)


NO_DEADLINE = Deadline()
