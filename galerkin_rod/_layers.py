"""The layers of the package: every import runs downward (``docs/architecture.md``).

:data:`LAYERS` lists the modules of ``galerkin_rod`` from the bottom up.  A
module may import any module of a lower layer, and a module of its own layer
as long as the imports inside the layer form no cycle; it never imports one of
a higher layer, at module level or inside a function.  A solver that needs
"the same discretisation with more modes" asks the discretisation
(``d.with_modes(n)``, :class:`galerkin_rod.problem.NestedDiscretization`)
instead of importing its class, and the front door passes a rod down to the
solvers instead of the solvers building one.

``tests/test_import_graph.py`` checks the whole package against this table
(:func:`violations` on every module's source, parsed with :mod:`ast`: module-
and function-level imports, relative and absolute).  Run
``python -m galerkin_rod._layers`` to print the graph's violations (none).
"""
from __future__ import annotations

__all__ = ["LAYERS", "layer_of", "imports_of", "violations"]

#: (layer, modules), bottom first.
LAYERS = (
    ("leaves", ("_version", "_layers", "_blas", "_kernels", "_progress", "params", "problem",
                "extrema", "estimates")),
    ("model", ("energy", "analytic", "pitchfork", "basis", "shapes", "branch", "newton")),
    ("discretisations", ("galerkin", "finite_differences", "first_integrals")),
    ("solvers", ("series", "continuation", "equilibrium", "reduction", "resolution",
                 "continuum")),
    ("front door", ("rods", "api")),
    ("apps", ("plotting", "study", "sweep", "cli", "__main__")),
    ("package", ("__init__",)),
)

_RANK = {m: i for i, (_, mods) in enumerate(LAYERS) for m in mods}
_PACKAGE = "galerkin_rod"


def layer_of(module):
    """``(rank, layer name)`` of a module of the package (KeyError if the table lacks it)."""
    rank = _RANK[module]
    return rank, LAYERS[rank][0]


def imports_of(source, modules, package=_PACKAGE):
    """The package modules that ``source`` imports, anywhere in it: ``[(module, lineno, text)]``.

    ``modules`` is the set of the package's module names (``from . import x``
    names a module if ``x`` is one, else the package's ``__init__``).
    Relative imports (the package is flat: ``from .x``, ``from . import x``) and
    absolute ``galerkin_rod...`` imports are resolved; imports of other
    packages (and relative ones reaching above the package) are ignored.
    """
    import ast

    out = []

    def target(dotted, names=()):
        parts = dotted.split(".") if dotted else []
        if parts and parts[0] == package:
            parts = parts[1:]
        if not parts:            # the package itself: its submodules by name, else __init__
            return [n if n in modules else "__init__" for n in names] or ["__init__"]
        return [parts[0]]

    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == package or alias.name.startswith(package + "."):
                    for t in target(alias.name):
                        out.append((t, node.lineno, f"import {alias.name}"))
        elif isinstance(node, ast.ImportFrom):
            names = [a.name for a in node.names]
            text = f"from {'.' * node.level}{node.module or ''} import {', '.join(names)}"
            if node.level > 1:
                continue
            if node.level:
                dotted = node.module or ""
            elif node.module == package or (node.module or "").startswith(package + "."):
                dotted = node.module
            else:
                continue
            for t in target(dotted, names):
                out.append((t, node.lineno, text))
    return out


def violations(sources, rank=None):
    """Imports of ``sources`` (module name -> source text) against the layering, as messages.

    ``rank``: module -> layer index (default :data:`LAYERS`).  Reported: a module
    missing from the table, an import of a higher layer (naming the line), and
    every cycle among the imports (within a layer).
    """
    rank = _RANK if rank is None else rank
    modules = set(sources)
    found, graph = [], {m: set() for m in sources}
    for mod, src in sorted(sources.items()):
        if mod not in rank:
            found.append(f"{mod}: not in the layer table")
            continue
        for dep, line, text in imports_of(src, modules):
            if dep == mod:
                continue
            if dep not in rank:
                found.append(f"{mod}:{line}: `{text}` imports {dep}, not in the layer table")
                continue
            graph[mod].add(dep)
            if rank[dep] > rank[mod]:
                found.append(f"{mod}:{line}: `{text}` imports {dep} (layer {rank[dep]}) from "
                             f"layer {rank[mod]}: an upward import")
    found.extend(f"import cycle among {', '.join(members)}: {' -> '.join(c)}"
                 for members, c in _cycles(graph))
    return found


def _cycles(graph):
    """``(members, cycle)`` per strongly connected component of more than one module (Tarjan)."""
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in graph:
                continue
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
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    out = []
    for comp in comps:                   # the shortest way back to the first member (BFS)
        start, members = comp[0], set(comp)
        prev, frontier = {start: None}, [start]
        while frontier and start not in [w for v in frontier for w in graph[v]]:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & members):
                    if w not in prev:
                        prev[w] = v
                        nxt.append(w)
            frontier = nxt
        last = next(v for v in frontier if start in graph[v])
        path = [last]
        while prev[path[-1]] is not None:
            path.append(prev[path[-1]])
        out.append((comp, path[::-1] + [start]))
    return out


def package_sources(root=None):
    """``{module: source}`` of every module file of the package (``root``: its folder)."""
    from pathlib import Path

    root = Path(__file__).resolve().parent if root is None else Path(root)
    return {p.stem: p.read_text(encoding="utf-8") for p in sorted(root.glob("*.py"))}


if __name__ == "__main__":
    problems = violations(package_sources())
    print("\n".join(problems) if problems else "the import graph runs downward: no violations")
    raise SystemExit(1 if problems else 0)
