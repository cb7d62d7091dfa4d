#!/usr/bin/env python3
"""Puts generated text between the markers of a Markdown file, or checks that it is there.

    splice.py [--check] FILE NAME < TEXT

replaces what lies between the lines `<!-- begin SCRIPT: NAME -->` and `<!-- end SCRIPT: NAME -->`
of FILE (SCRIPT is whatever script the markers name) by TEXT. With --check nothing is written:
the exit status is 1, with a diff on standard error, where FILE does not already hold TEXT there.
Used by docs/make_examples.sh and docs/make_readme_table.sh.
"""
import difflib
import re
import sys


def main():
    args = sys.argv[1:]
    check = args[:1] == ["--check"]
    if check:
        args = args[1:]
    if len(args) != 2:
        sys.exit(__doc__)
    path, name = args
    text = sys.stdin.read()
    if text and not text.endswith("\n"):
        text += "\n"
    with open(path, encoding="utf-8") as f:
        old = f.read()
    begin = re.compile(r"^<!-- begin [\w.]+: " + re.escape(name) + r" -->\n", re.M)
    end = re.compile(r"^<!-- end [\w.]+: " + re.escape(name) + r" -->$", re.M)
    b = begin.search(old)
    e = end.search(old, b.end()) if b else None
    if not b or not e:
        sys.exit(f"{path}: no markers for `{name}`")
    new = old[: b.end()] + text + old[e.start():]
    if check:
        if new != old:
            diff = difflib.unified_diff(
                old[b.end(): e.start()].splitlines(True),
                text.splitlines(True),
                f"{path} ({name}, as committed)",
                f"{path} ({name}, as generated)",
            )
            sys.stderr.writelines(diff)
            sys.exit(1)
        return
    if new != old:
        with open(path, "w", encoding="utf-8") as f:
            f.write(new)


if __name__ == "__main__":
    main()
