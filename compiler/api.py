"""The Python API: load a program, interpret it, check a schedule, compile it."""
from __future__ import annotations

from pathlib import Path

from compiler.frontend.parser import parse_file, parse_string
from compiler.semantics import ir
from compiler.semantics.resolve import resolve


def load_model(path: str | Path) -> ir.Model:
    """Parse and resolve a .gol file (with its includes)."""
    return resolve(parse_file(path), str(path))


def load_model_text(text: str, name: str = "<string>") -> ir.Model:
    return resolve(parse_string(text, name), name)
