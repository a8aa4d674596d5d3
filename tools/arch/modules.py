#!/usr/bin/env python3
"""No module cycles (issue 36): the dependencies among each crate's top-level modules.

For each crate under crates/ (and the root package's src/, if any), from its root's `mod`
declarations: crates/foo/src/a.rs or a/mod.rs is module `a`, its submodules count as `a`. A
module depends on another it names in `use crate::x`, a `crate::x::` path or a `super::` or
`self::` one resolved where it stands; a name of the root (`crate::Name`) counts as the module the
root's `use` takes it from, else is ignored (the root is every module's parent, not a layer).
What is under `#[cfg(test)]` (`mod tests`, test-only modules), comments and literals are skipped.

Prints each strongly connected component of more than one module, every edge with the file:line
of one use, and exits 1; else prints "ok: N crates, M modules, no module cycles".
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOKEN = re.compile(
    r"""(?P<skip>\s+|//[^\n]*)|(?P<open>/\*)|(?P<raw>b?r\#*")|(?P<str>b?"(?:\\.|[^"\\])*")
    |(?P<char>b?'(?:\\(?:u\{[0-9a-fA-F]+\}|x[0-9a-fA-F]{2}|.)|[^'\\])')|(?P<life>'\w+)
    |(?P<word>\$?[A-Za-z_]\w*|\d\w*)|(?P<punct>::|\#!?\[|.)""",
    re.X | re.S,
)


def tokens(text):
    """(text, line) of each word and punctuation mark; comments and literals left out."""
    out, pos, line = [], 0, 1
    while pos < len(text):
        m = TOKEN.match(text, pos)
        kind, end = m.lastgroup, m.end()
        if kind == "open":  # block comments nest
            depth = 1
            for c in re.compile(r"/\*|\*/").finditer(text, end):
                depth, end = depth + (1 if c.group() == "/*" else -1), c.end()
                if depth == 0:
                    break
        elif kind == "raw":
            end = text.index('"' + "#" * (m.group().count("#")), end) + 1 + m.group().count("#")
        elif kind in ("word", "punct"):
            out.append((m.group(), line))
        line += text.count("\n", pos, end)
        pos = end
    return out


def skip_group(toks, i):
    """The index after the bracketed group that opens at toks[i]."""
    depth = 0
    while True:
        depth += (toks[i][0] in ("{", "(", "[", "#[", "#![")) - (toks[i][0] in ("}", ")", "]"))
        i += 1
        if depth == 0 or i == len(toks):
            return i


def use_tree(toks, i, prefix, leaves):
    """Parses one use tree from toks[i] into leaves (path, alias, line); returns the index after."""
    path = list(prefix)
    while True:
        t, line = toks[i]
        if t == "{":
            i += 1
            while toks[i][0] != "}":
                i = use_tree(toks, i, path, leaves)
                i += toks[i][0] == ","
            return i + 1
        if t == "::":
            i += 1
            continue
        path.append(t)
        i += 1
        if toks[i][0] == "as":
            leaves.append((path, toks[i + 1][0], line))
            return i + 2
        if toks[i][0] != "::":
            leaves.append((path, None, line))
            return i


def scan(toks):
    """The paths a file names, (inline module path, path, alias, line, in use), and its `mod x;`."""
    found, children, inline, depth, i = [], [], [], 0, 0
    toks = toks + [("", 0)] * 3  # what a look-ahead past the end reads
    while i < len(toks):
        t, line = toks[i]
        if t in ("#[", "#!["):
            end = skip_group(toks, i)
            test = [x[0] for x in toks[i + 1 : end - 1]] == ["cfg", "(", "test", ")"]
            i = end
            if test and t == "#[":  # the item under it, whatever it is, is skipped
                while i < len(toks) and toks[i][0] not in (";", "{"):
                    i = skip_group(toks, i) if toks[i][0] in ("(", "[", "#[") else i + 1
                i = skip_group(toks, i) if i < len(toks) and toks[i][0] == "{" else i + 1
            continue
        if t == "{":
            depth += 1
        elif t == "}":
            depth -= 1
            if inline and inline[-1][1] == depth:
                inline.pop()
        elif t == "mod" and toks[i + 2][0] == ";" and not inline:
            children.append(toks[i + 1][0])
        elif t == "mod" and toks[i + 2][0] == "{":
            inline.append((toks[i + 1][0], depth))
        elif t == "use":
            leaves = []
            i = use_tree(toks, i + 1, [], leaves)
            found += [([n for n, _ in inline], p, a, ln, True) for p, a, ln in leaves]
            continue
        elif t in ("crate", "super", "self") and toks[i + 1][0] == "::" and toks[i - 1][0] != "::":
            path = [t]
            while toks[i + 1][0] == "::" and re.match(r"[A-Za-z_]", toks[i + 2][0]):
                path.append(toks[i + 2][0])
                i += 2
            found.append(([n for n, _ in inline], path, None, line, False))
        i += 1
    return found, children


def absolute(here, path):
    """The path from the crate root that `path`, named in module `here`, stands for, or None."""
    if path[0] == "crate":
        return path[1:]
    up = path.count("super")  # self:: is here, each super:: one module up
    if path[0] in ("self", "super") and up <= len(here):
        return here[: len(here) - up] + path[max(up, 1) :]
    return None


def crate_graph(root_file):
    """(modules, edges {(a, b): (file, line)}) of the crate whose root is root_file."""
    found_in, queue, modules = {}, [(root_file, [])], set()
    while queue:
        file, here = queue.pop()
        found, children = scan(tokens(file.read_text()))
        found_in[file] = (here, found)
        modules.update(here[:1])
        # The files of a.rs's submodules are in a/, those of lib.rs, main.rs and mod.rs beside it.
        beside = file.name in ("lib.rs", "main.rs", "mod.rs")
        base = file.parent if beside else file.parent / file.stem
        for c in children:
            child = base / f"{c}.rs"
            queue.append((child if child.exists() else base / c / "mod.rs", here + [c]))
    # The root's own imports: a name `crate::Name` reaches through them to its module.
    taken = {}
    for inline, path, alias, _, is_use in found_in[root_file][1]:
        whole = absolute(inline, path) or (path if path[0] in modules else None)
        if is_use and not inline and whole and whole[0] in modules and path[-1] != "*":
            taken[alias or (path[-2] if path[-1] == "self" else path[-1])] = whole[0]
    edges = {}
    for file, (here, found) in sorted(found_in.items()):
        for inline, path, _, line, _ in found if here else []:
            whole = absolute(here + inline, path)
            if not whole or whole[0] in ("*", "self"):
                continue
            target = whole[0] if whole[0] in modules else taken.get(whole[0])
            if target and target != here[0]:
                edges.setdefault((here[0], target), f"{file.relative_to(ROOT)}:{line}")
    return modules, edges


def cycles_of(nodes, edges):
    """The strongly connected components of more than one node (few nodes: by reachability)."""
    reach = {}
    for n in nodes:
        seen, todo = set(), [n]
        while todo:
            v = todo.pop()
            for w in [b for a, b in edges if a == v and b not in seen]:
                seen.add(w)
                todo.append(w)
        reach[n] = seen
    comps = {frozenset(m for m in nodes if m == n or n in reach[m] and m in reach[n]) for n in nodes}
    return sorted(sorted(c) for c in comps if len(c) > 1)


roots = [d / "src" / f for d in [ROOT, *sorted((ROOT / "crates").iterdir())]
         for f in ("lib.rs", "main.rs") if (d / "src" / f).exists()]
cycles, total = [], 0
for root_file in roots:
    modules, edges = crate_graph(root_file)
    total += len(modules)
    for comp in cycles_of(modules, edges):
        inside = sorted((e, at) for e, at in edges.items() if e[0] in comp and e[1] in comp)
        cycles.append((root_file.parent.parent.relative_to(ROOT), comp, inside))

if cycles:
    print("module cycles (each edge with one use that makes it):", file=sys.stderr)
    for crate, comp, inside in cycles:
        print(f"  {crate}: {', '.join(comp)}", file=sys.stderr)
        for (a, b), at in inside:
            print(f"    {a} -> {b}  ({at})", file=sys.stderr)
    sys.exit(1)
print(f"ok: {len(roots)} crates, {total} modules, no module cycles")
