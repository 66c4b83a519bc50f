"""Import structure of the ``musclewalk`` package: circles and up-arrows between floors.

Every module under ``musclewalk/`` is parsed with :mod:`ast` (nothing is imported) and each of its imports of a
``musclewalk`` module is resolved to the module it names (``from musclewalk.a import b`` is ``musclewalk.a.b``
where that is a module, else ``musclewalk.a``; relative imports are resolved too). Packages sit on floors::

    0  model, motion, configs, atomic_io, threads (and the package root)
    1  envs
    2  control, encoders, datasets, exo
    3  training
    4  evaluation
    5  cli, demo

and a module may import only from its own floor or below. The script prints

* circles: strongly connected components of more than one module in the graph of module-level imports
  (imports inside a function body run on call, not on import, and are left out; ``if TYPE_CHECKING:`` blocks
  never run and are left out too), and
* up-arrows: imports from a lower floor to a higher one, module-level or inside a function (a deferred import
  is still a dependency), each with its file and line,

and exits 1 if there are any, else 0. For information (they do not change the exit status) it also prints the
circles left once deferred imports are counted too (a function-level import that closes a loop) and the circles
between packages (``musclewalk.<part>``, every import counted), which a same-floor arrow back can close.

    python benchmarks/check_imports.py [--root musclewalk] [--json]
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

PACKAGE = "musclewalk"

#: Floor of each first-level part of the package (``musclewalk.<part>``); the package root itself is 0.
FLOORS: dict[str, int] = {
    "model": 0, "motion": 0, "configs": 0, "atomic_io": 0, "threads": 0,
    "envs": 1,
    "control": 2, "encoders": 2, "datasets": 2, "exo": 2,
    "training": 3,
    "evaluation": 4,
    "cli": 5, "demo": 5,
}


@dataclass(frozen=True)
class Import:
    """One import of ``target`` in ``source`` at ``line``; ``deferred`` if inside a function body."""

    source: str
    target: str
    line: int
    deferred: bool


def module_names(root: Path) -> dict[str, Path]:
    """``musclewalk.x.y`` -> its file, for every ``.py`` file under ``root`` (the package folder)."""
    out: dict[str, Path] = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def floor(module: str) -> int:
    """The floor of a ``musclewalk`` module; a part not in :data:`FLOORS` is an error."""
    parts = module.split(".")
    if len(parts) == 1:
        return 0
    try:
        return FLOORS[parts[1]]
    except KeyError:
        raise SystemExit(f"check_imports: {module} is in no floor; add {parts[1]!r} to FLOORS") from None


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _walk(body: Iterable[ast.stmt], deferred: bool) -> Iterator[tuple[ast.stmt, bool]]:
    """Import statements of ``body`` with whether each sits inside a function (``if TYPE_CHECKING`` skipped)."""
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, deferred
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield from _walk(node.body, True)
        elif isinstance(node, ast.If) and _is_type_checking(node.test):
            yield from _walk(node.orelse, deferred)
        else:
            for field in ("body", "orelse", "finalbody", "handlers", "cases"):
                children = getattr(node, field, None)
                if isinstance(children, list):
                    stmts = [c for c in children if isinstance(c, ast.stmt)]
                    for c in children:  # except handlers and match cases hold statements one level down
                        if isinstance(c, (ast.ExceptHandler, getattr(ast, "match_case", ast.ExceptHandler))):
                            stmts.extend(c.body)
                    yield from _walk(stmts, deferred)


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> list[Import]:
    """The ``musclewalk`` imports of one module, resolved to module names."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_pkg = path.name == "__init__.py"
    out: list[Import] = []
    for node, deferred in _walk(tree.body, False):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            assert isinstance(node, ast.ImportFrom)
            if node.level:
                base = module.split(".") if is_pkg else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            for a in node.names:
                sub = f"{prefix}.{a.name}"
                targets.append(sub if sub in modules else prefix)
        for t in targets:
            if t != PACKAGE and not t.startswith(PACKAGE + "."):
                continue
            while t not in modules and "." in t:  # ``import musclewalk.x.attr``-like: the nearest module
                t = t.rsplit(".", 1)[0]
            imp = Import(module, t, node.lineno, deferred)
            if t != module and imp not in out:
                out.append(imp)
    return out


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of ``graph``, each sorted, iteratively (no recursion limit)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    out.append(sorted(comp))
    return out


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    return sorted((c for c in strongly_connected(graph) if len(c) > 1), key=lambda c: c[0])


def package_of(module: str) -> str:
    """``musclewalk.<part>`` of a module (the package root for itself and its top-level modules' parts)."""
    return ".".join(module.split(".")[:2])


@dataclass
class Report:
    """What :func:`check` finds. ``circles`` and ``up_arrows`` fail the check; the other two are information."""

    modules: dict[str, Path]
    circles: list[list[str]]
    up_arrows: list[Import]
    deferred_circles: list[list[str]]
    package_circles: list[list[str]]

    @property
    def ok(self) -> bool:
        return not self.circles and not self.up_arrows


def check(root: Path) -> Report:
    """The import structure of the package at ``root``."""
    modules = module_names(root)
    edges = [imp for m, p in modules.items() for imp in imports_of(m, p, modules)]
    eager: dict[str, set[str]] = {m: set() for m in modules}
    every: dict[str, set[str]] = {m: set() for m in modules}
    packages: dict[str, set[str]] = {package_of(m): set() for m in modules}
    for e in edges:
        every[e.source].add(e.target)
        if not e.deferred:
            eager[e.source].add(e.target)
        if package_of(e.source) != package_of(e.target):
            packages[package_of(e.source)].add(package_of(e.target))
    up = sorted((e for e in edges if floor(e.target) > floor(e.source)), key=lambda e: (e.source, e.line))
    return Report(modules, _circles(eager), up, _circles(every), _circles(packages))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1] / PACKAGE,
                    help="the package folder (default: the musclewalk next to benchmarks/)")
    ap.add_argument("--json", action="store_true", help="print the findings as one JSON object instead")
    args = ap.parse_args(argv)
    r = check(args.root)
    if args.json:
        print(json.dumps({
            "modules": len(r.modules), "circles": r.circles, "deferred_circles": r.deferred_circles,
            "package_circles": r.package_circles,
            "up_arrows": [{"source": e.source, "target": e.target, "line": e.line, "deferred": e.deferred,
                           "source_floor": floor(e.source), "target_floor": floor(e.target)} for e in r.up_arrows],
        }, indent=1))
        return 0 if r.ok else 1
    print(f"{len(r.modules)} modules under {args.root}")
    print(f"circles (module-level imports): {len(r.circles)}")
    for c in r.circles:
        print("  " + " <-> ".join(c))
    print(f"up-arrows (lower floor -> higher floor): {len(r.up_arrows)}")
    for e in r.up_arrows:
        rel = r.modules[e.source].relative_to(args.root.parent)
        kind = "deferred" if e.deferred else "module-level"
        print(f"  {e.source} (floor {floor(e.source)}) -> {e.target} (floor {floor(e.target)})  "
              f"[{rel}:{e.line}, {kind}]")
    print(f"for information, circles counting deferred imports too: {len(r.deferred_circles)}")
    for c in r.deferred_circles:
        print("  " + " <-> ".join(c))
    print(f"for information, circles between packages (every import): {len(r.package_circles)}")
    for c in r.package_circles:
        print("  " + " <-> ".join(c))
    print("OK" if r.ok else "FAIL: circles or up-arrows")
    return 0 if r.ok else 1


if __name__ == "__main__":
    sys.exit(main())
