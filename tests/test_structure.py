"""The package's shape: imports flow one way (lazy imports included) and no class or function
outgrows a reader (docs/architecture.md)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {
    "planner": "stable_support.planner",
    "envs": "stable_support.envs",
    "app": "stable_support.app",
    "assets": "stable_support.assets",
}
LAYER = {"stable_support.assets": 0, "stable_support.planner": 1, "stable_support.envs": 2}
LAYER["stable_support.app"] = 3


def _modules() -> dict[str, Path]:
    out = {}
    for folder, name in PACKAGES.items():
        for path in (ROOT / folder).rglob("*.py"):
            rel = path.relative_to(ROOT / folder).with_suffix("").parts
            out[name if rel == ("__init__",) else f"{name}.{'.'.join(rel)}"] = path
    return out


def _imports(module: str, path: Path, known: set[str]) -> set[str]:
    """Every project module that ``module`` imports anywhere in its body (lazily or not)."""
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(max(node.level - 1, 0)):
                base = base.rsplit(".", 1)[0]
            target = (
                (base + ("." + node.module if node.module else "")) if node.level else node.module
            )
            names = [target] + [f"{target}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        found |= {n for n in names if n in known and n != module}
    return found


MODULES = _modules()
GRAPH = {m: _imports(m, p, set(MODULES)) for m, p in MODULES.items()}


def test_no_import_cycle_lazy_imports_included():
    state: dict[str, int] = {}
    cycles = []

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for n in sorted(GRAPH[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n) :] + [n])
            elif n not in state:
                visit(n, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(MODULES):
        if m not in state:
            visit(m, [])
    assert cycles == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_layers_import_only_downward(module):
    """planner <- envs <- app; assets below them all."""
    own = LAYER[".".join(module.split(".")[:2])]
    for target in GRAPH[module]:
        assert LAYER[".".join(target.split(".")[:2])] <= own, f"{module} imports {target}"


def test_no_class_over_300_lines_and_no_function_over_100():
    long = []
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > (300 if isinstance(node, ast.ClassDef) else 100):
                    long.append((module, node.name, lines))
    assert long == []


def test_no_module_over_800_lines():
    """A module past about 800 lines splits by kind (as planner/regions/ did)."""
    long = {m: n for m, p in MODULES.items() if (n := len(p.read_text().splitlines())) > 800}
    assert long == {}


def test_scripts_never_import_each_other():
    scripts = {p.stem for p in (ROOT / "scripts").glob("*.py")}
    for path in (ROOT / "scripts").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                if name in scripts:  # the helper modules (_common, _engines) are shared
                    assert name.startswith("_"), f"{path.name} imports the script {name}"


def _requirements() -> dict[str, object]:
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return {Requirement(r).name.lower(): Requirement(r) for r in project["dependencies"]}


def test_every_runtime_dependency_is_bounded_and_ci_tests_its_lowest_version():
    """Each runtime requirement has a lower and an upper bound, and .ci/lowest.txt (which CI
    installs with ``-c`` for a second run of the quick and portability tests) pins exactly the
    lower bounds, so the lowest allowed versions are the ones tested."""
    from packaging.version import Version

    pins = {}
    for line in (ROOT / ".ci" / "lowest.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            pins[name.strip().lower()] = Version(version.strip())
    reqs = _requirements()
    assert set(pins) == set(reqs)
    for name, req in reqs.items():
        ops = {s.operator: Version(s.version) for s in req.specifier}
        assert set(ops) == {">=", "<"}, f"{name}: {req.specifier} needs a lower and an upper bound"
        assert ops[">="] == pins[name], f"{name}: pyproject's >= {ops['>=']}, CI tests {pins[name]}"
        assert pins[name] in req.specifier


def test_the_readme_names_the_tested_dependency_range():
    readme = (ROOT / "README.md").read_text()
    for name, req in _requirements().items():
        ops = {spec.operator: spec.version for spec in req.specifier}
        row = f"| {name} | >={ops['>=']}, <{ops['<']} |"
        assert row in readme, f"README's table of tested versions lacks {row!r}"
