"""The fenced blocks of the Markdown docs and the ``<!-- doc-test: ... -->`` convention.

Used by tests/test_doc_examples.py (which runs them) and tests/test_docs.py. The convention is
documented in docs/development.md ("Running the documentation's examples").
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

ROOT = Path(__file__).resolve().parents[1]

#: Every Markdown file whose blocks run: the README and the site's pages.
DOC_FILES = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))

PYTHON = frozenset({"python"})
SHELL = frozenset({"bash", "sh", "shell"})
CONSOLE = frozenset({"console"})
RUN_LANGUAGES = PYTHON | SHELL | CONSOLE

MODES = ("write", "background", "covered-by")

_FENCE = re.compile(r"^(?P<fence>`{3,}|~{3,})(?P<info>[^`]*)$")
_DIRECTIVE = re.compile(r"^<!--\s*doc-test:\s*(?P<body>.*?)\s*-->\s*$")


def shown(path: Path) -> str:
    """A path relative to the repository when it is inside it (``docs/cli.md``)."""
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


@dataclass(frozen=True)
class Block:
    """One fenced block: where it is, its language, its text and its doc-test directive."""

    path: Path
    line: int  # 1-based line of the opening fence
    language: str
    text: str
    mode: Optional[str] = None  # None (run as its language), "write", "background", "covered-by"
    argument: str = ""

    @property
    def where(self) -> str:
        """``docs/cli.md:3``: the file (relative to the repository) and line of the fence."""
        return f"{shown(self.path)}:{self.line}"

    @property
    def runs(self) -> bool:
        """Whether the block is executed (python/shell/console, not covered-by)."""
        if self.mode == "write":
            return False
        if self.mode == "covered-by":
            return False
        return self.language in RUN_LANGUAGES


def parse_directive(body: str):
    """``("background", "nodes=/a/b")`` from the text of a ``doc-test:`` comment.

    Raises
    ------
    ValueError
        If the mode is not one of :data:`MODES` or has no argument.
    """
    mode, _, argument = body.partition(" ")
    if mode not in MODES:
        raise ValueError(f"doc-test mode {mode!r}: not one of {', '.join(MODES)}")
    if not argument.strip():
        raise ValueError(f"doc-test {mode}: needs an argument")
    return mode, argument.strip()


def extract(path: Path) -> list:
    """Every fenced block of a Markdown file, with the directive of the line before it.

    Raises
    ------
    ValueError
        For an unknown directive, a directive not followed by a fence, or a fence that is not
        closed; the message names the file and line.
    """
    lines = path.read_text(encoding="utf-8").split("\n")
    blocks = []
    pending = None  # (line number, mode, argument) of a directive on the previous line
    i = 0
    while i < len(lines):
        line = lines[i]
        directive = _DIRECTIVE.match(line)
        if directive:
            try:
                mode, argument = parse_directive(directive.group("body"))
            except ValueError as exc:
                raise ValueError(f"{shown(path)}:{i + 1}: {exc}") from None
            pending = (i + 1, mode, argument)
            i += 1
            continue
        fence = _FENCE.match(line)
        if fence:
            marker = fence.group("fence")
            language = fence.group("info").strip().split(" ")[0] if fence.group("info") else ""
            end = i + 1
            closing = re.compile(re.escape(marker[0]) + "{%d,}\\s*" % len(marker))
            while end < len(lines) and not closing.fullmatch(lines[end]):
                end += 1
            if end == len(lines):
                raise ValueError(f"{shown(path)}:{i + 1}: fence not closed")
            mode, argument = (pending[1], pending[2]) if pending else (None, "")
            blocks.append(Block(path, i + 1, language, "\n".join(lines[i + 1:end]) + "\n",
                                mode, argument))
            pending = None
            i = end + 1
            continue
        if pending is not None:
            raise ValueError(f"{shown(path)}:{pending[0]}: a doc-test comment must be "
                             "on the line just before a fence")
        i += 1
    return blocks


def command_lines(text: str) -> list:
    """The commands of a shell block, one per line (``\\`` continuations joined; blank lines
    and whole-line comments dropped)."""
    commands, current = [], ""
    for raw in text.splitlines():
        if raw.rstrip().endswith("\\"):
            current += raw.rstrip()[:-1] + " "
            continue
        current += raw
        if current.strip() and not current.lstrip().startswith("#"):
            commands.append(current.strip())
        current = ""
    return commands


def console_parts(text: str):
    """``(script, expected_lines)`` of a console block: the ``$ `` lines are the commands, the
    other lines their output with spaces collapsed (a line ``...`` stands for lines left out
    and is not expected; see :func:`printed`)."""
    script, expected = [], []
    for raw in text.splitlines():
        if raw.startswith("$ "):
            script.append(raw[2:])
        elif raw.strip() and raw.strip() != "...":
            expected.append(" ".join(raw.split()))
    return "\n".join(script) + "\n", expected


def printed(expected: str, lines) -> bool:
    """Whether an expected output line (spaces collapsed) is one of ``lines``; ``...`` inside
    it stands for any text (a path that differs between machines)."""
    pattern = re.compile(".*".join(re.escape(part) for part in expected.split("...")))
    return any(pattern.fullmatch(" ".join(line.split())) for line in lines)


def background_nodes(argument: str) -> list:
    """The node names of ``nodes=/ns/a,/ns/b`` (a background directive's argument).

    Raises
    ------
    ValueError
        If the argument does not name the nodes.
    """
    options = dict(part.split("=", 1) for part in shlex.split(argument) if "=" in part)
    if "nodes" not in options:
        raise ValueError(f"doc-test background {argument!r}: needs nodes=/ns/node,...")
    return [name for name in options["nodes"].split(",") if name]
