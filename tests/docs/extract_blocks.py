#!/usr/bin/env python3
"""Extracts the fenced code blocks of a Markdown guide into files, so that a test can run them.

A block to extract opens with its language and a file name, and may carry more attributes:

    ```c file=controller.c
    ```sh file=run-curve.sh env=curve

Every fenced block of a guide checked this way must name its file: one without (or two with
the same name) is an error, so no block of the guide escapes its test.

    extract_blocks.py GUIDE.md OUTDIR [--only NAME]...   writes the blocks (or only NAME)
    extract_blocks.py GUIDE.md --list                     prints lang, file, attributes
Exit status 0, or 2 with one line on stderr naming the guide's line.
"""
from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

FENCE = re.compile(r"^(```+)\s*(.*)$")


@dataclass
class Block:
    lang: str
    file: str
    line: int                      # of the opening fence, from 1
    attrs: dict[str, str] = field(default_factory=dict)
    text: str = ""


class GuideError(ValueError):
    pass


def parse(path: Path) -> list[Block]:
    """The guide's fenced blocks, in order; GuideError for one without file= or a repeat."""
    blocks: list[Block] = []
    lines = path.read_text().splitlines(keepends=True)
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i].rstrip("\n"))
        if not m:
            i += 1
            continue
        fence, info = m.group(1), m.group(2).split()
        start = i + 1
        i += 1
        body: list[str] = []
        while i < len(lines) and lines[i].rstrip("\n").rstrip() != fence:
            body.append(lines[i])
            i += 1
        if i == len(lines):
            raise GuideError(f"{path}:{start}: code block not closed")
        i += 1
        attrs = dict(a.split("=", 1) for a in info[1:] if "=" in a)
        if not info or "file" not in attrs:
            raise GuideError(f"{path}:{start}: code block without a language and file=NAME "
                             "(every block of this guide is run by its test)")
        if any(b.file == attrs["file"] for b in blocks):
            raise GuideError(f"{path}:{start}: a second block named {attrs['file']}")
        name = attrs.pop("file")
        if "/" in name or name.startswith("."):
            raise GuideError(f"{path}:{start}: file={name}: a plain file name, please")
        blocks.append(Block(info[0], name, start, attrs, "".join(body)))
    return blocks


def write(blocks: list[Block], out: Path, only: list[str] | None = None) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for b in blocks:
        if only and b.file not in only:
            continue
        p = out / b.file
        p.write_text(b.text)
        written.append(p)
    missing = set(only or []) - {p.name for p in written}
    if missing:
        raise GuideError(f"no block named {', '.join(sorted(missing))}")
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Extract a guide's ```LANG file=NAME blocks.")
    ap.add_argument("guide", type=Path)
    ap.add_argument("outdir", type=Path, nargs="?")
    ap.add_argument("--only", action="append", metavar="NAME")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    try:
        blocks = parse(a.guide)
        if a.list:
            for b in blocks:
                extra = " ".join(f"{k}={v}" for k, v in b.attrs.items())
                print(f"{b.lang}\t{b.file}\t{extra}".rstrip())
            return 0
        if a.outdir is None:
            ap.error("OUTDIR or --list")
        write(blocks, a.outdir, a.only)
    except (OSError, GuideError) as e:
        print(f"extract_blocks: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
