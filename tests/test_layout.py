"""The layout keeps its rules: rclpy only in the node layer, no first-party import cycle.

Both checks are static (``ast`` over the sources of the three packages, nothing imported),
and they count every import statement wherever it stands: at module level, inside a
function, under ``if TYPE_CHECKING:``. A lazy import hides a cycle from Python, not from
this test.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("aclm_msgs_json", "aclm_airspace", "aclm_planner")
#: the ROS layer: a module may import rclpy only inside one of these folders of a package
ROS_FOLDERS = ("nodes", "ros")
#: package docstrings not checked yet: mavlink/__init__.py is being edited on branch ``reliability``
#: (issue 12); it omits ``protocol``. Remove the entry once that branch is merged.
DOC_PENDING: set[str] = set()


def _modules() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the three packages."""
    out = {}
    for pkg in PACKAGES:
        root = REPO / pkg
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """Every import in a file: (module, names imported from it, line)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found.extend((alias.name, [], node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.module, [alias.name for alias in node.names], node.lineno))
        elif isinstance(node, ast.ImportFrom):
            raise AssertionError(f"{path}:{node.lineno}: relative import (the project imports absolutely)")
    return found


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """First-party module -> first-party modules it imports (``from a import b`` counts a.b if a module)."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for mod, path in modules.items():
        for target, names, _ in _imports(path):
            if target.split(".")[0] not in PACKAGES:
                continue
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in modules]
            for dep in subs or [target]:
                if dep in modules and dep != mod:
                    graph[mod].add(dep)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_first_party_import_cycle():
    found = cycles(import_graph(_modules()))
    assert not found, "import cycles between first-party modules: " + "; ".join(" <-> ".join(c) for c in found)


def test_cycle_finder_sees_a_lazy_cycle(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("import aclm_planner.b\n")
    b.write_text("def f():\n    from aclm_planner import a\n")
    graph = import_graph({"aclm_planner.a": a, "aclm_planner.b": b})
    assert cycles(graph) == [["aclm_planner.a", "aclm_planner.b"]]


def _in_ros_layer(module: str) -> bool:
    return any(part in ROS_FOLDERS for part in module.split(".")[1:-1])


def test_rclpy_only_in_the_node_layer():
    offenders = []
    for mod, path in _modules().items():
        if _in_ros_layer(mod):
            continue
        for target, _, line in _imports(path):
            if target.split(".")[0] == "rclpy":
                offenders.append(f"{path.relative_to(REPO)}:{line}")
    assert not offenders, "rclpy imported outside nodes/ and ros/: " + ", ".join(offenders)


@pytest.mark.parametrize("module", ["aclm_planner.nodes.planner_node", "aclm_msgs_json.ros.qos",
                                    "aclm_airspace.nodes.airspace_node"])
def test_node_layer_is_where_rclpy_is_imported(module):
    assert _in_ros_layer(module)
    assert any(t.split(".")[0] == "rclpy" for t, _, _ in _imports(_modules()[module]))


def test_every_subpackage_maps_its_modules():
    """Each package folder has an ``__init__.py`` docstring naming every module in it."""
    missing = []
    for pkg in PACKAGES:
        for init in sorted((REPO / pkg / pkg).rglob("__init__.py")):
            if "schemas" in init.parts or str(init.relative_to(REPO)) in DOC_PENDING:
                continue
            doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
            for path in sorted(init.parent.glob("*.py")):
                if path.name != "__init__.py" and path.stem not in doc:
                    missing.append(f"{init.relative_to(REPO)}: {path.stem}")
            for sub in sorted(p for p in init.parent.iterdir() if (p / "__init__.py").is_file()):
                if sub.name not in doc:
                    missing.append(f"{init.relative_to(REPO)}: {sub.name}/")
    assert not missing, "modules not named in their package docstring: " + ", ".join(missing)


def _doc_sections(path: Path) -> set[str]:
    """Section numbers ("3", "3.8") and appendix letters ("A") of a markdown file's headings."""
    found = set()
    for line in path.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#+ (?:(\d+(?:\.\d+)*)\.?|Appendix ([A-Z]))[ :]", line)
        if m:
            found.add(m.group(1) or m.group(2))
    return found


def test_algorithm_citations_point_into_the_repository():
    """Every ``ALGORITHM.md <section>`` cited by the code names a heading of docs/ALGORITHM.md."""
    sections = _doc_sections(REPO / "docs" / "ALGORITHM.md")
    cite = re.compile(r"ALGORITHM\.md(?: section)? (?:(\d+(?:\.\d+)*)(?:-(\d+(?:\.\d+)*))?|Appendix ([A-Z]))")
    missing = []
    for path in [*_modules().values(), *sorted((REPO / "tests").glob("*.py")), *sorted((REPO / "scripts").glob("*"))]:
        if not path.is_file():
            continue
        for m in cite.finditer(path.read_text(encoding="utf-8")):
            for ref in filter(None, m.groups()):
                if ref not in sections:
                    missing.append(f"{path.relative_to(REPO)}: {ref}")
    assert not missing, "citations of sections docs/ALGORITHM.md does not have: " + ", ".join(missing)


def _diagram_entries(text: str) -> tuple[set[str], set[str]]:
    """Files and folders of the tree diagram between ``<!-- layout:begin/end -->`` (repo paths)."""
    block = text.split("<!-- layout:begin -->", 1)[1].split("<!-- layout:end -->", 1)[0]
    files: set[str] = set()
    folders: set[str] = set()
    stack: list[tuple[int, str]] = []
    for line in block.splitlines():
        if line.startswith("aclm_"):
            root = line.split()[0].rstrip("/")
            stack = [(0, root)]
            folders.add(stack[0][1])
            continue
        stripped = line.lstrip("│├└─ ")
        if not stripped or stripped.startswith("```") or not stack:
            continue
        depth = (len(line) - len(stripped)) // 4
        while len(stack) > 1 and stack[-1][0] >= depth:
            stack.pop()
        parent = stack[-1][1]
        tokens = stripped.split()
        if tokens[0].endswith("/"):
            path = parent + "/" + tokens[0].rstrip("/")
            folders.add(path)
            stack.append((depth, path))
            continue
        files.update(parent + "/" + t for t in tokens if t.endswith(".py"))
    return files, folders


def test_architecture_diagram_matches_the_folders():
    files, folders = _diagram_entries((REPO / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8"))
    actual = {str(p.relative_to(REPO)) for p in _modules().values() if p.name != "__init__.py"}
    packages = {str(p.parent.relative_to(REPO)) for p in _modules().values() if p.name == "__init__.py"}
    assert files == actual, f"not in the diagram: {sorted(actual - files)}; not on disk: {sorted(files - actual)}"
    assert packages <= folders, f"packages missing from the diagram: {sorted(packages - folders)}"
    assert all((REPO / f).is_dir() for f in folders), [f for f in folders if not (REPO / f).is_dir()]


def _group(module: str) -> str:
    """A module's layer: its package for cross-package edges, else its subpackage (or top module)."""
    parts = module.split(".")
    return ".".join(parts[:2])


def test_no_cycle_between_packages_or_subpackages():
    """Layers point one way: aclm_msgs_json <- aclm_airspace <- aclm_planner, and inside each
    package no two subpackages (or top-level modules) need each other."""
    graph = import_graph(_modules())
    packages: dict[str, set[str]] = {p: set() for p in PACKAGES}
    layers: dict[str, set[str]] = {}
    for mod, deps in graph.items():
        layers.setdefault(_group(mod), set())
        for dep in deps:
            a, b = mod.split(".")[0], dep.split(".")[0]
            if a != b:
                packages[a].add(b)
            elif _group(mod) != _group(dep):
                layers[_group(mod)].add(_group(dep))
                layers.setdefault(_group(dep), set())
    assert packages["aclm_msgs_json"] == set() and packages["aclm_airspace"] <= {"aclm_msgs_json"}, packages
    found = cycles(layers)
    assert not found, "subpackages that import each other: " + "; ".join(" <-> ".join(c) for c in found)
