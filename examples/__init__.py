"""The example programs and the monitor's observation file, shipped with tgolc as package data.

    tgolc example --list                 # every example, with its first comment line
    tgolc example coffee.gol -o DIR      # coffee.gol and the files it includes, into DIR

`path(name)` finds an example inside the installed package (the benchmark suites read them from
there); `write_out` copies one, with everything it includes, so that it runs where it is written.
A file already there with other content is never replaced without `force`; each file is written
atomically (a temporary file in the same directory, then renamed).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from tgolc.compiler.errors import UsageError

DIR = Path(__file__).resolve().parent
KINDS = (".gol", ".txt")


def names() -> list[str]:
    """The file names of the shipped examples, sorted."""
    return sorted(p.name for p in DIR.iterdir() if p.suffix in KINDS)


def path(name: str) -> Path:
    """The shipped example `name` (`coffee.gol`, or `coffee` for the program)."""
    for candidate in (name, f"{name}.gol"):
        if candidate in names():
            return DIR / candidate
    raise UsageError(f"no example named {name!r}", hint=f"the examples are: {', '.join(names())}")


def describe(name: str) -> str:
    """The example's first comment line (its title)."""
    for line in path(name).read_text(encoding="utf-8").splitlines():
        text = line.strip().lstrip("%#").strip()
        if text:
            return text
    return ""


def needed(name: str) -> list[Path]:
    """The example and, depth first, every file it includes (each once), as the parser reads them."""
    from tgolc.compiler.frontend import ast
    from tgolc.compiler.frontend.parser import parse_text, read_source

    first = path(name)
    if first.suffix != ".gol":
        return [first]
    out: list[Path] = []

    def visit(file: Path) -> None:
        out.append(file)
        for decl in parse_text(read_source(file)):
            target = (file.parent / decl.path).resolve() if isinstance(decl, ast.Include) else None
            if target is not None and target not in out:
                visit(target)

    visit(first)
    return out


def write_out(name: str, directory: str | Path, force: bool = False) -> list[tuple[Path, str]]:
    """Copy the example and what it includes into `directory`; (target, 'written' | 'unchanged')."""
    directory = Path(directory)
    files = [(src, directory / src.relative_to(DIR)) for src in needed(name)]
    clash = [t for s, t in files if t.exists() and t.read_bytes() != s.read_bytes()]
    if clash and not force:
        raise UsageError(f"{', '.join(map(str, clash))} exist{'s' if len(clash) == 1 else ''} with other content; "
                         "refusing to overwrite", hint="choose another directory with -o or pass --force")
    done = []
    for src, target in files:
        if target.exists() and target.read_bytes() == src.read_bytes():
            done.append((target, "unchanged"))
            continue
        _write_atomically(target, src.read_bytes())
        done.append((target, "written"))
    return done


def _write_atomically(target: Path, data: bytes) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def command(args) -> int:
    """`tgolc example [NAME] [--list] [-o DIR] [--force]`."""
    if args.list or not args.name:
        for n in names():
            print(f"{n:28} {describe(n)}")
        return 0
    for target, what in write_out(args.name, args.output_dir, args.force):
        print(f"{what}: {target}")
    return 0
