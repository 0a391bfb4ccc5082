#!/usr/bin/env python3
"""Prints the shape of the Rust sources: files over a line limit, the longest functions, and the
cycles between modules of one crate.

    python3 scripts/structure.py [--limit 600] [--top 10]

A module is a file (`foo.rs` or `foo/mod.rs`). Module A uses module B when A names a path into B
(`use crate::b::...`, `super::b::...`, `crate::b::f(...)` in code); a module's uses of its own
ancestors and descendants are not counted (a parent declares its children, and `use super::*` is
how a child shares its parent's names). A cycle is a strongly connected set of two or more
modules under the remaining uses. Functions are measured from their `fn` line to the brace that
closes their body; comments inside count, doc comments before do not.
"""

import argparse
import os
import re
import sys
from collections import defaultdict

ROOTS = ["src"] + [os.path.join("crates", c, "src") for c in sorted(os.listdir("crates"))]
FN = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)")
PATH = re.compile(r"\b(crate|super)((?:::\w+)+)")


def rust_files(root):
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith(".rs"):
                yield os.path.join(dirpath, f)


def module_of(root, path):
    """The module path (a tuple) of a file under a crate root."""
    rel = os.path.relpath(path, root)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return tuple(rel)


def longest_functions(files, top):
    found = []
    for path in files:
        lines = open(path, encoding="utf-8").read().split("\n")
        in_tests = False
        for i, line in enumerate(lines):
            if re.match(r"^\s*#\[cfg\(test\)\]", line):
                in_tests = True
            m = FN.match(line)
            if not m or in_tests:
                continue
            depth, opened = 0, False
            for j in range(i, len(lines)):
                code = lines[j].split("//")[0]
                if not opened and code.rstrip().endswith(";") and "{" not in code:
                    break  # a declaration without a body
                depth += code.count("{") - code.count("}")
                opened = opened or "{" in code
                if opened and depth <= 0:
                    found.append((j - i + 1, path, i + 1, m.group(6)))
                    break
    found.sort(reverse=True)
    return found[:top]


def resolve(modules, here, segments):
    """The longest known module that `segments` (a path from `here`) names, or None."""
    kind, rest = segments[0], segments[1:]
    if kind == "crate":
        base = ()
    else:
        base = here[:-1]
        while rest and rest[0] == "super":
            base, rest = base[:-1], rest[1:]
    best = None
    for k in range(len(rest) + 1):
        cand = base + tuple(rest[:k])
        if cand in modules:
            best = cand
    return best


def cycles(root):
    files = list(rust_files(root))
    modules = {module_of(root, f): f for f in files}
    uses = defaultdict(set)
    for mod, path in modules.items():
        text = open(path, encoding="utf-8").read()
        text = re.sub(r"//[^\n]*", "", text)
        # `use super::{a, b::c}` groups: expand one level of braces.
        for m in re.finditer(r"\b(crate|super)((?:::\w+)*)::\{([^{}]*)\}", text):
            head = [m.group(1)] + [s for s in m.group(2).split("::") if s]
            for item in m.group(3).split(","):
                item = item.strip().split(" as ")[0]
                if item and item != "self" and item != "*":
                    target = resolve(modules, mod, head + [s for s in item.split("::") if s])
                    if target is not None:
                        uses[mod].add(target)
        for m in PATH.finditer(text):
            segments = [m.group(1)] + [s for s in m.group(2).split("::") if s]
            target = resolve(modules, mod, segments)
            if target is not None:
                uses[mod].add(target)
    related = lambda a, b: a[: len(b)] == b or b[: len(a)] == a
    graph = {m: {t for t in uses[m] if not related(m, t)} for m in modules}
    # Tarjan's strongly connected components.
    index, low, stack, on, out = {}, {}, [], set(), []
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(modules):
        if v not in index:
            visit(v)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=int, default=600)
    ap.add_argument("--top", type=int, default=10)
    args = ap.parse_args()
    files = sorted(f for r in ROOTS + ["tests"] for f in rust_files(r))
    long = [(sum(1 for _ in open(f, encoding="utf-8")), f) for f in files]
    over = sorted((n, f) for n, f in long if n > args.limit)
    print(f"files over {args.limit} lines: {len(over)}")
    for n, f in over:
        print(f"  {n:5} {f}")
    print(f"longest functions (outside #[cfg(test)]):")
    for n, path, line, name in longest_functions([f for r in ROOTS for f in rust_files(r)], args.top):
        print(f"  {n:5} {path}:{line} {name}")
    total = 0
    for root in ROOTS:
        for comp in cycles(root):
            total += 1
            print(f"cycle in {root}: " + " <-> ".join("::".join(m) or "(root)" for m in comp))
    print(f"module cycles: {total}")


if __name__ == "__main__":
    main()
