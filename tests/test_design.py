"""The structure the package promises: no import circle, nothing in the generic
solver or the numerics imports upwards, a configuration is an object (one module
and one registry line), a law is an object, and a small public API."""

import ast
import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import flowthreshold as ft
from flowthreshold import configurations

PKG = Path(ft.__file__).parent
LOW = {"numerics": {"numerics", "errors"},
       "stability": {"stability", "numerics", "errors", "checks", "materials"}}


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).with_suffix("")
        yield ".".join(rel.parts), path


def _imports(name, path):
    """Package modules imported by one module (relative and absolute imports)."""
    tree = ast.parse(path.read_text())
    pkg = name.split(".")[:-1] if not path.name == "__init__.py" else name.split(".")
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - node.level + 1] if node.level > 1 else pkg
                target = ".".join([*base, *(node.module.split(".") if node.module else [])])
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            elif node.module and node.module.startswith("flowthreshold"):
                names = [node.module[len("flowthreshold."):]] if node.module != "flowthreshold" else []
            else:
                continue
            out.update(n.strip(".") for n in names if n)
    mods = {m for m, _ in _modules()}
    return {m for m in out if m in mods or f"{m}.__init__" in mods}


def _graph():
    return {name: {m if m in dict(_modules()) else f"{m}.__init__" for m in _imports(name, path)} - {name}
            for name, path in _modules()}


def test_no_import_circle():
    g = _graph()
    state = {}

    def visit(n, stack):
        state[n] = 1
        for m in g.get(n, ()):
            if state.get(m) == 1:
                raise AssertionError(f"import circle: {' -> '.join([*stack, n, m])}")
            if m not in state:
                visit(m, [*stack, n])
        state[n] = 2

    for n in g:
        if n not in state:
            visit(n, [])


@pytest.mark.parametrize("low", sorted(LOW))
def test_nothing_below_imports_upwards(low):
    for name, deps in _graph().items():
        if name.split(".")[0] == low:
            for d in deps:
                assert d.split(".")[0] in LOW[low], f"{name} imports {d}"


def _code_strings(path):
    """The string constants of a module's code (docstrings left out)."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                docs.add(id(first.value))
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in docs]


def test_configurations_are_objects_named_in_one_place():
    """Outside configurations/, no code compares or lists a configuration name, and
    no code outside materials.py compares a law's name."""
    names = set(configurations.REGISTRY)
    for name, path in _modules():
        if name.startswith("configurations"):
            continue
        strings = _code_strings(path)
        for n in names:
            assert n not in strings, f"{name} names {n!r}"
        if name != "materials":
            assert not re.search(r"""law(\.name)?\s*[!=]=\s*["']""", path.read_text()), f"{name} compares a law"


def test_registry_is_read_only_and_one_line_per_configuration():
    with pytest.raises(TypeError):
        configurations.REGISTRY["new"] = None  # type: ignore[index]
    init = (PKG / "configurations" / "__init__.py").read_text()
    for cfg in configurations.REGISTRY.values():
        module = type(cfg).__module__.rsplit(".", 1)[-1]
        assert init.count(f"from .{module} import CONFIGURATION") == 1
    with pytest.raises(ft.InputError, match="allowed: incline, shear-gravity, annular, chute, planar-shear"):
        configurations.get("annulus")


def test_public_api_is_small_and_importable():
    assert len(ft.__all__) <= 36  # thresholds, any mu-field, steady flow, materials, results, errors
    for name in ft.__all__:
        assert getattr(ft, name) is not None
    with pytest.raises(AttributeError):
        ft.nonexistent  # noqa: B018


def test_every_module_imports_on_its_own():
    for info in pkgutil.walk_packages(ft.__path__, "flowthreshold."):
        if not info.name.endswith("__main__"):  # that one runs the command line
            importlib.import_module(info.name)


def test_the_suite_runs_against_the_installed_package():
    """The package under test is the installed distribution: from site-packages for
    a regular install (what CI does: a packaging mistake would fail here), from the
    source tree only for an editable one."""
    import json
    from importlib.metadata import distributions

    # the installed .dist-info (a build leaves a flowthreshold.egg-info in the source tree too)
    dist = next(d for d in distributions(name="flowthreshold") if str(d._path).endswith(".dist-info"))  # type: ignore[attr-defined]
    direct = dist.read_text("direct_url.json")
    editable = bool(direct and json.loads(direct).get("dir_info", {}).get("editable"))
    source = (Path(__file__).resolve().parent.parent / "flowthreshold").resolve()
    from_source = Path(ft.__file__).resolve().parent == source
    assert from_source == editable, (ft.__file__, editable)
    assert (Path(ft.__file__).parent / "data" / "bench_references.csv").exists()
    assert (Path(ft.__file__).parent / "py.typed").exists()
