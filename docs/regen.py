"""Rewrite the command printouts in the Markdown pages from the commands themselves.

A block to regenerate is marked in the page by the command it shows::

    <!-- regen: avubench fit-table --paper-table --out DIR -->
    ```
    … what the command prints …
    ```
    <!-- /regen -->

A block marked ``<!-- regen slow: … -->`` is one whose command takes minutes: it is rewritten and
checked only with ``--slow``.

``python docs/regen.py`` runs each marked command (``avubench …`` as ``python -m avubench …``, in
a fresh temporary folder that ``DIR`` in the command stands for) and writes what it prints to
standard output between the markers; ``python docs/regen.py --check`` rewrites nothing and exits 1
if a block differs from what its command prints now. The folder's path is printed back as ``DIR``,
trailing blanks are dropped, and the machine line (``machine: …``), round-off (a number below 1e-9
written with an exponent) and a run's wall-clock time (the number of a table's ``seconds`` row, as
``avubench dataset`` prints it) are left out of the comparison, so that a block written on one
machine is fresh on another. The docs build (``docs/conf.py``) runs the
check and warns, an error under ``-W``, for each stale block.

Mark as plain ``regen`` only commands that take seconds: the build runs them all.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Block", "blocks", "command_output", "comparable", "main", "pages", "regenerate", "stale_blocks"]

DOCS = Path(__file__).resolve().parent
#: The pages with marked blocks: the chapters and the README.
PAGES = ("*.md", "../README.md")
BLOCK = re.compile(
    r"^<!-- regen(?P<slow> slow)?: (?P<command>[^\n]+?) -->\n```\n(?P<body>.*?)^```\n<!-- /regen -->$",
    re.DOTALL | re.MULTILINE,
)
MACHINE = re.compile(r"machine: [^\n]*")
ROUND_OFF = re.compile(r"-?\d(\.\d+)?e-(09|[1-9]\d)\b")
SECONDS = re.compile(r"^(seconds\s*│\s*)\d+(\.\d+)?$", re.MULTILINE)


@dataclass(frozen=True)
class Block:
    """One marked block: its page, the line of its marker (1-based), its command, its text, whether slow."""

    page: Path
    line: int
    command: str
    body: str
    span: tuple[int, int]  # of the body, in characters of the page's text
    slow: bool = False


def pages(docs: Path = DOCS) -> list[Path]:
    """The Markdown pages that may hold marked blocks, in a fixed order."""
    found = {p.resolve() for pattern in PAGES for p in docs.glob(pattern)}
    return sorted(found)


def blocks(page: Path, slow: bool = True) -> list[Block]:
    """The marked blocks of one page, in the page's order; without ``slow``, the quick ones only."""
    text = page.read_text(encoding="utf-8")
    found = [
        Block(
            page, text.count("\n", 0, m.start()) + 1, m["command"], m["body"], m.span("body"), bool(m["slow"])
        )
        for m in BLOCK.finditer(text)
    ]
    return [b for b in found if slow or not b.slow]


def command_output(command: str) -> str:
    """What ``command`` (``avubench …``, ``DIR`` for a fresh folder) prints to standard output, tidied.

    Raises
    ------
    ValueError
        If the command is not an ``avubench`` command.
    RuntimeError
        If it exits with a status other than 0, with its standard error's last lines.
    """
    argv = shlex.split(command)
    if not argv or argv[0] != "avubench":
        raise ValueError(f"a regenerated block runs an avubench command, not {command!r}")
    with tempfile.TemporaryDirectory(prefix="avubench-regen-") as tmp:
        out = str(Path(tmp) / "out")
        args = [a.replace("DIR", out) for a in argv[1:]]
        env = {**os.environ, "COLUMNS": "250", "NO_COLOR": "1"}
        r = subprocess.run(
            [sys.executable, "-m", "avubench", *args], cwd=tmp, env=env, capture_output=True, text=True
        )
        if r.returncode != 0:
            tail = "\n".join(r.stderr.strip().splitlines()[-5:])
            raise RuntimeError(f"`{command}` exited with {r.returncode}: {tail}")
        text = r.stdout.replace(out, "DIR").replace(tmp, "DIR")
    lines = [line.rstrip() for line in text.splitlines()]
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines) + "\n"


def comparable(text: str) -> str:
    """The text as blocks are compared: trailing blanks, the machine line, round-off and the
    ``seconds`` row's time left out."""
    text = "\n".join(line.rstrip() for line in text.strip().splitlines())
    return SECONDS.sub(r"\1…", ROUND_OFF.sub("0", MACHINE.sub("machine: …", text)))


def _fresh(blocks_: list[Block]) -> Iterator[tuple[Block, str]]:
    for b in blocks_:
        yield b, command_output(b.command)


def stale_blocks(
    docs: Path = DOCS, slow: bool = False, chosen: list[Path] | None = None
) -> list[tuple[str, str]]:
    """``(page:line, command)`` of every block whose command prints otherwise now (as :func:`comparable`).

    The pages are ``chosen`` (default: all of :func:`pages`); without ``slow`` the blocks marked slow
    are not run."""
    stale = []
    for page in chosen or pages(docs):
        for b, new in _fresh(blocks(page, slow)):
            if comparable(new) != comparable(b.body):
                stale.append((f"{page.name}:{b.line}", b.command))
    return stale


def regenerate(page: Path, slow: bool = False) -> int:
    """Rewrite the page's marked blocks with what their commands print; the number of blocks changed."""
    text = page.read_text(encoding="utf-8")
    changed = 0
    for b, new in reversed(list(_fresh(blocks(page, slow)))):  # from the end: spans before stay valid
        if comparable(new) != comparable(b.body):  # a new machine line alone rewrites nothing
            text = text[: b.span[0]] + new + text[b.span[1] :]
            changed += 1
    if changed:
        page.write_text(text, encoding="utf-8")
    return changed


def main(argv: list[str] | None = None) -> int:
    """``python docs/regen.py [--check] [PAGE…]``: rewrite (or check) the marked blocks."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pages", nargs="*", type=Path, help="Markdown pages (default: docs/*.md and README.md)")
    ap.add_argument("--check", action="store_true", help="rewrite nothing; exit 1 if a block is stale")
    ap.add_argument("--slow", action="store_true", help="the blocks marked slow too (minutes each)")
    args = ap.parse_args(argv)
    chosen = [p.resolve() for p in args.pages] or pages()
    if args.check:
        stale = stale_blocks(slow=args.slow, chosen=chosen)
        for where, command in stale:
            print(f"{where}: the block of `{command}` is stale", file=sys.stderr)
        return 1 if stale else 0
    for page in chosen:
        n = regenerate(page, args.slow)
        print(f"{page.name}: {len(blocks(page, args.slow))} blocks run, {n} rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
