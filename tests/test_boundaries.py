"""The two programs stay apart and no module imports one that imports it back.

``annpd_cli`` talks to a vehicle only through MAVLink and starts ``sim`` only as a process; ``sim``
never imports ``annpd_cli``. Every import statement counts: at the top, inside a function, under
``TYPE_CHECKING`` (a reader follows them all). Read from the sources with ``ast``, not by importing.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("annpd_cli", "sim")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {
        _module_name(path): path
        for package in PACKAGES
        for path in (ROOT / package).rglob("*.py")
        if path.name != "_compiled.py"  # the build's record, not a source
    }


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The modules of ours that ``name`` imports, by any import statement anywhere in it."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # ``from package import module`` depends on the module; other names on ``base`` itself
            # (a package's __init__ runs first either way: that is not an edge of its own).
            submodules = [f"{base}.{alias.name}" for alias in node.names if f"{base}.{alias.name}" in modules]
            targets = submodules if len(submodules) == len(node.names) else [base, *submodules]
        else:
            continue
        found.update(target for target in targets if target in modules and target != name)
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_annpd_cli_and_sim_never_import_each_other() -> None:
    crossings = sorted(
        f"{module} imports {target}"
        for module, targets in _graph().items()
        for target in targets
        if module.split(".")[0] != target.split(".")[0]
    )
    assert crossings == []


def test_no_module_imports_one_that_imports_it_back() -> None:
    graph = _graph()
    cycles = []
    # Tarjan's strongly connected components: a component of more than one module is a cycle.
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for target in graph[module]:
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in on_stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == module:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for module in sorted(graph):
        if module not in index:
            visit(module)
    assert cycles == []


def test_the_graph_sees_imports_inside_functions_and_type_checking_blocks() -> None:
    # The flight task imports its session inside a function, and the CLI its commands: both must
    # be edges, or the cycle test above could not fail on such an import.
    graph = _graph()
    assert "annpd_cli.flight.session" in graph["annpd_cli.flight.fly"]
    assert any(target.startswith("annpd_cli.commands") for target in graph["annpd_cli.cli"])
