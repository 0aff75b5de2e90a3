#!/usr/bin/env python3
"""Measures the house: lines per folder, functions over 80 lines, the longest files.

usage: tests/tools/house_metrics.py [DIR]   (default: the current folder; git-tracked files)

A C function is counted from its opening brace at column 0 to the closing brace at column 0
(the project's clang-format style puts both there), plus its signature lines.
"""
import collections
import os
import subprocess
import sys


def main():
    if len(sys.argv) > 2 or (len(sys.argv) == 2 and sys.argv[1] in ("-h", "--help")):
        print(__doc__.strip())
        return 0 if len(sys.argv) == 2 else 2
    top = sys.argv[1] if len(sys.argv) == 2 else "."
    files = subprocess.run(["git", "-C", top, "ls-files", "*.c", "*.h", "*.py", "*.sh",
                            "CMakeLists.txt", "*.cmake", "*.js", "*.mjs"],
                           check=True, capture_output=True, text=True).stdout.split()
    per_dir = collections.Counter()
    sizes = []
    long_fns = []
    for f in files:
        path = os.path.join(top, f)
        try:
            lines = open(path, encoding="utf-8", errors="replace").read().split("\n")
        except OSError:
            continue
        n = len(lines) - (1 if lines and lines[-1] == "" else 0)
        parts = f.split("/")
        key = "/".join(parts[:2]) if parts[0] in ("client",) and len(parts) > 2 else parts[0] if len(parts) > 1 else "."
        per_dir[key] += n
        sizes.append((n, f))
        if f.endswith(".c"):
            start = None
            for i, line in enumerate(lines):
                if line.startswith("{"):
                    start = i
                    sig = i - 1
                    while sig > 0 and lines[sig - 1].strip() and not lines[sig - 1].startswith(("}", "/", "#", " *")) \
                            and not lines[sig - 1].rstrip().endswith(";"):
                        sig -= 1
                    start = sig
                elif line.startswith("}") and start is not None:
                    length = i - start + 1
                    if length > 80:
                        name = lines[start].split("(")[0].split()[-1].lstrip("*") if "(" in lines[start] else lines[start]
                        long_fns.append((length, f"{f}:{start + 1} {name}"))
                    start = None
    print("lines per folder:")
    for d, n in sorted(per_dir.items()):
        print(f"  {d:28s} {n:7d}")
    print(f"  {'total':28s} {sum(per_dir.values()):7d}")
    print(f"functions over 80 lines: {len(long_fns)}")
    for length, where in sorted(long_fns, reverse=True):
        print(f"  {length:5d} {where}")
    print("longest files:")
    for n, f in sorted(sizes, reverse=True)[:5]:
        print(f"  {n:6d} {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
