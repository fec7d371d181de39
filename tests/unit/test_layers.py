"""The package's layers, read from its source with ast (nothing is imported): the report
(bedload/report/) reads files and renders them, so it imports none of what makes them
(the engines, the native model, the cross-check, the bench, the campaign); and no two
modules of bedload import each other, directly or round a longer loop. Imports inside
functions count too: a deferred import hides a loop from Python at import time, not from
the reader."""

from __future__ import annotations

import ast
from pathlib import Path

import bedload

PACKAGE = Path(bedload.__file__).parent
REPORT = "bedload.report"
# what the report must not import: the producers of the files it reads, and the campaign
# that runs them (the campaign imports the report, not the other way round)
PRODUCERS = ("bedload.engines", "bedload.native", "bedload.crosscheck", "bedload.bench",
             "bedload.campaign")
# (module, what it imports) the rule lets through, each for its reason
ALLOWED = {
    # The equivalence section shows the engines' own tables of how each treats each
    # element of the model, resolved for the report's scenes by bedload.engines.equivalence:
    # the facts live in the engine modules, and nothing runs. A copy written by the
    # campaign would leave `bedload report` of a plain run directory without them.
    ("bedload.report.sections.equivalence", "bedload.engines"),
    # The codes' names, their order and their colours are the registry's (bedload.engines),
    # declared once for every output; importing the registry imports no engine.
    ("bedload.report.figures", "bedload.engines"),
    ("bedload.report.sections.performance", "bedload.engines"),
}


def modules() -> dict:
    """{dotted name: (path, is a package)} of every module of bedload."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


def imports(name: str, path: Path, package: bool, known) -> set:
    """The modules of bedload that module `name` imports, anywhere in it. `from X import
    Y` is module X.Y where that is a module, else X."""
    here = name.split(".") if package else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(here[:len(here) - node.level + 1] + [node.module or ""]) \
                if node.level else node.module
            base = base.rstrip(".")
            found |= {f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                      for a in node.names}
    return {m for m in found if m in known and m != name}


def graph() -> dict:
    known = modules()
    return {name: imports(name, path, package, known)
            for name, (path, package) in known.items()}


def cycles(edges: dict) -> list:
    """The strongly connected components of more than one module (Tarjan's algorithm,
    iterative): each holds a loop of imports."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_report_imports_none_of_the_producers():
    edges = graph()
    assert any(m.startswith(REPORT + ".") for m in edges)  # the walk found the report
    wrong = sorted((module, target) for module, targets in edges.items()
                   if module == REPORT or module.startswith(REPORT + ".")
                   for target in targets
                   if target.startswith(PRODUCERS) and (module, target) not in ALLOWED)
    assert not wrong, wrong
    for module, target in ALLOWED:  # an exception no longer needed goes
        assert target in edges[module], (module, target)


def test_no_modules_import_each_other():
    assert not cycles(graph())


def test_a_loop_is_found():
    """The search itself: a loop of three, and one of two beside a module outside both."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"a"}, "c": {"c"}, "d": set()}) == [["a", "b"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
