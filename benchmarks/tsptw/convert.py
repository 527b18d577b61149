"""Read TSPTW instance files (López-Ibáñez & Blum format) and write them as .gol data files.

    python -m tgolc.benchmarks.tsptw.convert benchmarks/data/tsptw/dumas/n20w20.001.txt -o out/ [--program compact]

writes out/n20w20_001_txt.gol and, beside it, the domain it includes (tsptw_domain.gol), so the
output directory stands alone. The format, shared by every set in benchmarks/data/tsptw (dumas, gendreau, langevin,
solomon_pesant, solomon_potvin_bengio, afg) whatever the file's extension (.txt, .dat, .tw, none):

    N                      number of nodes, depot included (node 0)
    d[0][0] ... d[0][N-1]  N rows of the travel-time matrix, row = from; d[i][j] includes the
    ...                    service time at i (so the diagonal may be non-zero: Pesant, Potvin)
    a_0 b_0                N windows [earliest, latest], the depot first
    # comment              '#' starts a comment anywhere ("# Sum of service times: 250")

Numbers are integers (Dumas, Gendreau, AFG) or decimals (Langevin: 1 place, Pesant and Potvin:
up to 4). They are kept exactly, as the decimal strings of the file, since .gol numbers are exact
rationals. Some Potvin files start with a blank line; the parser reads whitespace-separated tokens
and checks that exactly 1 + N*N + 2N of them are present.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

DOMAIN = Path(__file__).resolve().parent / "tsptw_domain.gol"


@dataclass(frozen=True)
class Instance:
    name: str
    dist: tuple[tuple[str, ...], ...]  # dist[i][j] as written in the file (exact decimal strings)
    windows: tuple[tuple[str, str], ...]  # (earliest, latest) per node, depot first

    @property
    def nodes(self) -> int:
        return len(self.windows)

    @property
    def customers(self) -> int:
        return self.nodes - 1

    def d(self, i: int, j: int) -> Fraction:
        return Fraction(self.dist[i][j])

    def window(self, i: int) -> tuple[Fraction, Fraction]:
        a, b = self.windows[i]
        return Fraction(a), Fraction(b)


class FormatError(ValueError):
    pass


def _tokens(text: str) -> list[str]:
    return [tok for line in text.splitlines() for tok in line.split("#", 1)[0].split()]


def _number(tok: str, where: str) -> str:
    try:
        Fraction(tok)
    except ValueError:
        raise FormatError(f"{where}: {tok!r} is not a number") from None
    return tok


def parse(path: str | Path) -> Instance:
    """One instance file -> Instance, with the token count checked."""
    path = Path(path)
    return parse_text(path.read_text(), path.name, str(path))


def parse_text(text: str, name: str, where: str | None = None) -> Instance:
    """An instance file's text -> Instance (`name` is the file name, `where` the place for messages)."""
    path = where or name
    toks = _tokens(text)
    if not toks:
        raise FormatError(f"{path}: empty file")
    try:
        n = int(toks[0])
    except ValueError:
        raise FormatError(f"{path}: the first number must be the node count, not {toks[0]!r}") from None
    want = 1 + n * n + 2 * n
    if len(toks) != want:
        raise FormatError(f"{path}: {n} nodes need {want} numbers, the file has {len(toks)}")
    vals = [_number(t, str(path)) for t in toks[1:]]
    dist = tuple(tuple(vals[i * n:(i + 1) * n]) for i in range(n))
    rest = vals[n * n:]
    windows = tuple((rest[2 * i], rest[2 * i + 1]) for i in range(n))
    return Instance(name, dist, windows)


def node_name(i: int) -> str:
    return "depot" if i == 0 else f"c{i}"


def _num(tok: str) -> str:
    """A file number as a .gol number literal (no sign, no exponent; exact)."""
    f = Fraction(tok)
    if f < 0:
        raise FormatError(f"negative number {tok}: .gol data here expects non-negative times")
    s = tok.lstrip("+")
    if "e" in s.lower():
        return str(f) if f.denominator == 1 else f"{f.numerator}/{f.denominator}"
    if s.startswith("."):
        s = "0" + s
    if s.endswith("."):
        s = s[:-1]
    return s


def to_gol(inst: Instance, domain: str | Path = DOMAIN, main: bool = True, include: str | None = None) -> str:
    """The instance as a .gol file that includes the TSPTW domain: by `include` when given (a path
    relative to where the file is written, as `write` does), else by the domain's absolute path
    (for text parsed in this process, never for a file that is kept)."""
    n = inst.nodes
    lines = [f"% TSPTW instance {inst.name}: {inst.customers} customers, written by benchmarks/tsptw/convert.py",
             f"sort Node = {{{', '.join(node_name(i) for i in range(n))}}};",
             f'include "{include or Path(domain).resolve()}";', ""]
    a0, b0 = inst.windows[0]
    lines += [f"initially start = {_num(a0)};", f"due = {_num(b0)};", ""]
    lines += [f"window({node_name(i)}, {_num(a)}, {_num(b)});" for i, (a, b) in enumerate(inst.windows) if i]
    lines.append("")
    for i in range(n):
        # the diagonal is never travelled (travel needs i != j) and is left out
        lines.append(" ".join(f"dist({node_name(i)}, {node_name(j)}) = {_num(inst.dist[i][j])};"
                              for j in range(n) if j != i))
    if main:
        lines += ["", "main { visitAll }"]
    return "\n".join(lines) + "\n"


PROGRAMS = {"standard": DOMAIN, "compact": DOMAIN.parent / "tsptw_compact_domain.gol"}


def write(path: str | Path, directory: str | Path, program: str = "standard") -> Path:
    """Convert one instance file into `directory`; see `write_instance`."""
    return write_instance(parse(path), directory, program)


def write_instance(inst: Instance, directory: str | Path, program: str = "standard") -> Path:
    """Write the instance as `<name>.gol` with its domain file beside it, included by its file name,
    so that the directory can be moved or copied to another machine as it is."""
    domain = PROGRAMS[program]
    directory = Path(directory)
    beside = directory / domain.name
    if not beside.exists() or beside.read_text() != domain.read_text():
        beside.write_text(domain.read_text())
    out = directory / (inst.name.replace(".", "_") + ".gol")
    out.write_text(to_gol(inst, domain, include=domain.name))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="convert TSPTW instance files to .gol")
    ap.add_argument("files", nargs="+")
    ap.add_argument("-o", "--output-dir", default=".")
    ap.add_argument("--program", default="standard", choices=list(PROGRAMS),
                    help="include tsptw_domain.gol (travel + serve) or tsptw_compact_domain.gol (one visit action)")
    a = ap.parse_args(argv)
    Path(a.output_dir).mkdir(parents=True, exist_ok=True)
    for f in a.files:
        print(write(f, a.output_dir, a.program))
    return 0


if __name__ == "__main__":
    sys.exit(main())
