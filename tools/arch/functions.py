#!/usr/bin/env python3
"""Functions longer than a screen (issue 36): every `fn` whose body spans more than 80 lines.

Reads the Rust files under crates/*/src and tools/*/src, not under a tests/ or benches/ folder
nor declared `#[cfg(test)] mod x;`. With comments, strings, raw strings and char literals blanked,
each `fn` with a body counts from the line of `fn` to that of the brace closing its body (brace
matching); an item under `#[cfg(test)]` or `#[test]` and all inside it are skipped. Prints
`LINES path:line name` for each, longest first, and a summary line; with `--max N`, exits 1 when
more than N are listed.
"""

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LIMIT = 80
# What a literal or comment can start with (a raw string's or byte literal's prefix ends no word).
START = re.compile(r"""//|/\*|(?<![\w])b?r\#*"|(?<![\w])b?["']|["']""")
CHAR = re.compile(r"""'(?:\\(?:u\{[0-9a-fA-F]+\}|x[0-9a-fA-F]{2}|.)|[^'\\\n])'""")
TEST_ATTR = re.compile(r"#\[\s*(?:cfg\s*\(\s*test\s*\)|test)\s*\]")
FN = re.compile(r"\bfn\s+(\w+)")


def blank(text):
    """text with every comment and literal turned to spaces, its newlines kept."""
    out, pos = [], 0
    while m := START.search(text, pos):
        out.append(text[pos : m.start()])
        tok, end = m.group(), m.end()
        if tok == "//":
            end = text.find("\n", end)
            end = len(text) if end < 0 else end
        elif tok == "/*":
            end = comment_end(text, m.start())
        elif "r" in tok:
            hashes = tok.count("#")
            end = text.index('"' + "#" * hashes, end) + 1 + hashes
        elif tok.endswith('"'):
            while text[end] != '"':
                end += 2 if text[end] == "\\" else 1
            end += 1
        else:  # a char literal, or a lifetime or label left as it stands
            c = CHAR.match(text, m.end() - 1)
            end = c.end() if c else m.end()
        out.append(re.sub(r"[^\n]", " ", text[m.start() : end]))
        pos = end
    out.append(text[pos:])
    return "".join(out)


def comment_end(text, i):
    """The index after the block comment that opens at text[i]; block comments nest."""
    depth = 0
    while i < len(text):
        pair = text[i : i + 2]
        depth += {"/*": 1, "*/": -1}.get(pair, 0)
        i += 2 if pair in ("/*", "*/") else 1
        if depth == 0:
            break
    return i


def closing(code, i):
    """The index of the bracket that closes the one at code[i]."""
    depth = 0
    for m in re.compile(r"[{}()\[\]]").finditer(code, i):
        depth += 1 if m.group() in "{([" else -1
        if depth == 0:
            return m.start()
    return len(code) - 1


def item_end(code, i):
    """The index where the item that starts at code[i] ends: its `;`, or its body's `}`."""
    m = re.compile(r"[;{]").search(code, i)
    if m is None:
        return len(code) - 1
    return m.start() if m.group() == ";" else closing(code, m.start())


def body_start(code, i):
    """The index of the `{` that opens the body of the fn at code[i], or None for `fn f();`."""
    while True:
        m = re.compile(r"[;{(\[<]|->").search(code, i)
        if m is None or m.group() == ";":
            return None
        if m.group() == "{":
            return m.start()
        i = closing(code, m.start()) + 1 if m.group() in "([" else m.end()


def functions(code):
    """(lines, line, name) of each fn with a body in code that is not test code; test modules."""
    skipped, test_mods = [], []
    for m in TEST_ATTR.finditer(code):
        end = item_end(code, m.end())
        skipped.append((m.start(), end))
        decl = re.match(r"\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", code[m.end() : end + 1])
        if decl:
            test_mods.append(decl.group(1))
    found = []
    for m in FN.finditer(code):
        if any(a <= m.start() <= b for a, b in skipped):
            continue
        start = body_start(code, m.end())
        if start is None:
            continue
        first = code.count("\n", 0, m.start()) + 1
        last = code.count("\n", 0, closing(code, start)) + 1
        found.append((last - first + 1, first, m.group(1)))
    return found, test_mods


def sources():
    """The Rust source files to read, test module files left out."""
    files = sorted(p for pattern in ("crates/*/src/**/*.rs", "tools/*/src/**/*.rs")
                   for p in ROOT.glob(pattern)
                   if not {"tests", "benches"} & set(p.relative_to(ROOT).parts))
    codes, tests = {}, set()
    for f in files:
        codes[f], mods = functions(blank(f.read_text()))
        beside = f.name in ("lib.rs", "main.rs", "mod.rs")
        base = f.parent if beside else f.parent / f.stem
        tests.update(base / n for n in mods)
    return {f: found for f, found in codes.items()
            if not any(f == t.with_suffix(".rs") or t in f.parents for t in tests)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, help="exit 1 when more than this many are listed")
    args = parser.parse_args()
    found = sources()
    long = sorted(((n, f.relative_to(ROOT), line, name)
                   for f, fns in found.items() for n, line, name in fns if n > LIMIT),
                  key=lambda r: (-r[0], str(r[1]), r[2]))
    for n, path, line, name in long:
        print(f"{n:5} {path}:{line} {name}")
    total = sum(len(fns) for fns in found.values())
    print(f"{len(long)} of {total} functions in {len(found)} files span more than {LIMIT} lines"
          + (f" (at most {args.max} allowed)" if args.max is not None else ""))
    if args.max is not None and len(long) > args.max:
        sys.exit(1)


main()
