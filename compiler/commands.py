"""Subcommands provided by the compiler (registered into the CLI)."""
from __future__ import annotations


def register(sub, output_args, positive) -> None:
    return None
