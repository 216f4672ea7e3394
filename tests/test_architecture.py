"""The layers of docs/architecture.md hold in the tree: no package imports one of its own or a
higher layer, no module imports itself back, and the paths the page names exist."""

import ast
import re

import pytest
from conftest import ROOT

PACKAGE = ROOT / "uvtool"
DOC = ROOT / "docs" / "architecture.md"


def layers():
    """{package: layer} from the table of docs/architecture.md."""
    text = DOC.read_text()
    table = text[text.index("<!-- layers"):]
    out = {}
    for line in table.splitlines()[1:]:
        m = re.match(r"\|\s*(\d+)\s*\|([^|]*)\|", line)
        if m:
            for name in re.findall(r"`([^`]+)`", m.group(2)):
                out[name] = int(m.group(1))
        elif out and not line.startswith("|"):
            break
    return out


def modules():
    """{dotted module name: path} of every module of the package (a compiled module, by its C
    source: it imports nothing of uvtool)."""
    out = {}
    for p in sorted(PACKAGE.rglob("*.py")) + sorted(PACKAGE.rglob("*.c")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def imports(name, path, known):
    """Modules of uvtool that `name` imports anywhere in its file (functions included).

    ``from . import x`` counts as importing the submodule ``x`` when there is one."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found = set()
    if path.suffix == ".c":
        return found
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("uvtool"):
                continue
            subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in known]
            found.update(subs or [target])
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("uvtool"))
    # an import names the deepest module that exists
    out = set()
    for t in found:
        while t not in known and "." in t:
            t = t.rpartition(".")[0]
        if t != name:
            out.add(t)
    return out


def package_of(module):
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "uvtool"


@pytest.fixture(scope="module")
def graph():
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def test_every_package_has_a_layer(graph):
    table = layers()
    missing = sorted({package_of(m) for m in graph} - set(table))
    assert not missing, f"packages missing from docs/architecture.md's layer table: {missing}"
    gone = sorted(set(table) - {package_of(m) for m in graph})
    assert not gone, f"the layer table names packages that do not exist: {gone}"


def test_no_module_imports_its_own_or_a_higher_layer(graph):
    table = layers()
    bad = []
    for mod, targets in graph.items():
        a = package_of(mod)
        for t in targets:
            b = package_of(t)
            if a != b and table[b] >= table[a]:
                bad.append(f"{mod} (layer {table[a]}) imports {t} (layer {table[b]})")
    assert not bad, "\n".join(sorted(bad))


def test_no_import_cycle(graph):
    # Tarjan's strongly connected components; any component of two or more modules is a cycle
    index, low, stack, on, cycles = {}, {}, [], set(), []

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
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_checker_finds_a_planted_violation(tmp_path):
    """The walk sees imports inside functions and relative imports, so the tests above can fail."""
    src = tmp_path / "uvtool" / "io" / "x.py"
    src.parent.mkdir(parents=True)
    src.write_text("def f():\n    from ..jobs.report import Clock\n    from . import formats\n")
    known = {"uvtool.io.x": src, "uvtool.jobs.report": None, "uvtool.jobs": None, "uvtool.io.formats": None,
             "uvtool.io": None}
    assert imports("uvtool.io.x", src, known) == {"uvtool.jobs.report", "uvtool.io.formats"}
    table = layers()
    assert table[package_of("uvtool.jobs.report")] > table[package_of("uvtool.io.x")]


def test_paths_named_in_the_architecture_page_exist():
    text = DOC.read_text()
    names = set(re.findall(r"`([a-z_]+(?:/[a-z_<>]+)*\.py)`", text))
    names = {n for n in names if "<" not in n}
    missing = [n for n in sorted(names) if not ((PACKAGE / n).exists() or (ROOT / n).exists())]
    assert not missing, f"docs/architecture.md names files that do not exist: {missing}"
    dotted = set(re.findall(r"`((?:[a-z_]+\.)+[A-Za-z_]+)`", text))
    known = modules()
    bad = []
    for d in sorted(dotted):
        d = d[len("uvtool."):] if d.startswith("uvtool.") else d
        mod = "uvtool." + d
        while mod not in known and mod.count(".") > 1:
            mod = mod.rpartition(".")[0]
        if mod not in known:
            bad.append(d)
        elif mod != "uvtool." + d:
            attr = ("uvtool." + d)[len(mod) + 1:].split(".")[0]
            if not re.search(rf"^(def|class) {attr}\b|^{attr}\s*=", known[mod].read_text(), re.M):
                bad.append(d)
    assert not bad, f"docs/architecture.md names modules or attributes that do not exist: {bad}"


def test_every_folder_of_the_package_is_a_regular_package():
    # setuptools' find_packages ships only folders with an __init__.py: a folder without one
    # works in the source tree and is missing from the wheel
    missing = [str(d.relative_to(ROOT)) for d in PACKAGE.rglob("*") if d.is_dir() and d.name != "__pycache__"
               and not (d / "__init__.py").exists()]
    assert not missing, f"folders without __init__.py: {missing}"
