"""The package's layout: imports flow one way, case -> scene -> runtime -> physics -> io -> analysis (the CLI and
the package's top on top), and no two modules import each other, directly or through others. Read from the source
with `ast`, every import counted, those inside functions too."""

import ast
import os

from support import REPO

PACKAGE = os.path.join(REPO, "mps_warp")
# Each subpackage may import those of lower rank and its own modules. errors and kernels are leaves.
RANK = {"errors": 0, "kernels": 0, "case": 1, "scene": 2, "runtime": 3, "physics": 4, "io": 5, "analysis": 6}
TOP = 7  # mps_warp/__init__.py, cli.py, api.py, sweep.py, __main__.py


def _modules() -> dict[str, str]:
    """Dotted module name -> file path, for every module of mps_warp."""
    out = {}
    for folder, _, files in os.walk(PACKAGE):
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                rel = os.path.relpath(path, REPO)[:-3].replace(os.sep, ".")
                out[rel[: -len(".__init__")] if rel.endswith(".__init__") else rel] = path
    return out


def _imports(module: str, path: str) -> set[str]:
    """The mps_warp modules `module` imports (absolute names; `from . import x` resolved)."""
    package = module if path.endswith("__init__.py") else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(open(path).read())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = [target] + [f"{target}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        found.update(n for n in names if n == "mps_warp" or n.startswith("mps_warp."))
    return found


def _rank(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return TOP
    return RANK.get(parts[1], TOP)


def test_imports_flow_one_way():
    modules = _modules()
    wrong = []
    for module, path in modules.items():
        for target in _imports(module, path):
            if target not in modules and target.rsplit(".", 1)[0] in modules:
                target = target.rsplit(".", 1)[0]  # `from pkg import name` of a non-module name
            if target == "mps_warp" or target not in modules:
                continue
            same = module.split(".")[:2] == target.split(".")[:2]
            if not same and _rank(target) >= _rank(module) and not (_rank(module) == TOP and _rank(target) == TOP):
                wrong.append(f"{module} imports {target}")
    assert not wrong, "imports against the layout's direction:\n" + "\n".join(sorted(wrong))


def test_no_import_cycles():
    modules = _modules()
    graph = {}
    for module, path in modules.items():
        targets = set()
        for target in _imports(module, path):
            if target not in modules and target.rsplit(".", 1)[0] in modules:
                target = target.rsplit(".", 1)[0]
            if target in modules and target != module and target != "mps_warp":
                targets.add(target)
        graph[module] = targets
    cycles = []
    state = {}

    def visit(node, stack):
        state[node] = "open"
        for nxt in graph[node]:
            if state.get(nxt) == "open":
                cycles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = "done"

    for node in graph:
        if node not in state:
            visit(node, [node])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_solver_never_imports_post_processing():
    modules = _modules()
    for module, path in modules.items():
        if _rank(module) <= RANK["physics"]:
            assert not any(t.startswith(("mps_warp.io", "mps_warp.analysis")) for t in _imports(module, path)), module
