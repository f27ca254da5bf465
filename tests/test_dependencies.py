"""pyproject.toml declares what the shipped code imports, and imports what it declares.

The imports are read from the source with ``ast``; each third-party module is mapped to the
distribution that installed it in this environment (its RECORD), independently of pyproject.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from functools import cache
from importlib.metadata import distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SHIPPED = sorted({name.split(".")[0] for name in PYPROJECT["tool"]["setuptools"]["packages"]})

#: Runtime dependencies the code does not import, and why they are declared all the same.
DECLARED_NOT_IMPORTED = {
    # the robot data the loaders read; the loaders pin its version, so the two are kept together
    "example-robot-data": "data of example-robot-data-loaders",
}

#: Extras that carry tools for developers, not features of the library.
TOOL_EXTRAS = {"test", "dev", "bench"}


def _name(requirement: str) -> str:
    return canonical(re.split(r"[\s<>=!~;\[(]", requirement.strip(), maxsplit=1)[0])


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _runtime() -> set[str]:
    return {_name(r) for r in PYPROJECT["project"]["dependencies"]}


def _extras() -> dict[str, set[str]]:
    optional = PYPROJECT["project"].get("optional-dependencies", {})
    return {extra: {_name(r) for r in reqs} for extra, reqs in optional.items()}


@cache
def _module_owners() -> dict[str, set[str]]:
    """Top-level module name -> installed distributions with files in it, from their RECORDs.

    Reads the files below any ``site-packages`` folder, so the cmeel wheels (pin,
    example-robot-data-loaders), which install under ``cmeel.prefix/lib/.../site-packages``, count.
    Several distributions may share a module folder (mujoco's studio wheels add to ``mujoco/``).
    """
    owners: dict[str, set[str]] = {}
    for dist in distributions():
        name = canonical(dist.metadata["Name"])
        for file in dist.files or []:
            parts = file.parts
            if "site-packages" in parts:
                parts = parts[parts.index("site-packages") + 1 :]
            if len(parts) == 1 and not parts[0].endswith((".py", ".so")):
                continue
            top = parts[0].split(".")[0] if len(parts) == 1 else parts[0]
            if top.isidentifier():
                owners.setdefault(top, set()).add(name)
    return owners


def _imports(module_file: Path, top: bool = True) -> list[tuple[str, bool]]:
    """(module, imported when the module loads) for every absolute import in a file.

    With ``top`` the top-level module's name; otherwise the dotted name, and for ``from P import
    N`` also ``P.N`` (which is a module when N is one).
    """
    tree = ast.parse(module_file.read_text())
    at_load = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
            if not top:
                names += [f"{node.module}.{alias.name}" for alias in node.names]
        else:
            continue
        found += [(name.split(".")[0] if top else name, id(node) in at_load) for name in names]
    return found


def _module_name(file: str) -> str:
    parts = Path(file).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _loaded_only_on_demand(files: set[str]) -> set[str]:
    """The files among ``files`` that no shipped module imports when it loads, except each other.

    A module that imports an optional dependency at load time is fine when the modules that do not
    need the extra reach it only from inside a function (``wmm_pin.physics.plant`` behind
    ``wmm_pin.physics.__getattr__``).
    """
    gated = set(files)
    while True:
        names = {_module_name(f) for f in gated}
        leaking = set()
        for package in SHIPPED:
            for file in (ROOT / package).rglob("*.py"):
                importer = str(file.relative_to(ROOT))
                if importer in gated:
                    continue
                for module, at_load in _imports(file, top=False):
                    if at_load and module in names:
                        leaking |= {f for f in gated if _module_name(f) == module}
        if not leaking:
            return gated
        gated -= leaking


@cache
def third_party_imports() -> dict[str, dict[str, bool]]:
    """Module -> {file: imported at load} for every third-party import in the shipped packages."""
    result: dict[str, dict[str, bool]] = {}
    for package in SHIPPED:
        for file in sorted((ROOT / package).rglob("*.py")):
            for module, at_load in _imports(file):
                if module in sys.stdlib_module_names or module in SHIPPED or module == "__future__":
                    continue
                files = result.setdefault(module, {})
                name = str(file.relative_to(ROOT))
                files[name] = files.get(name, False) or at_load
    return result


def test_every_imported_module_is_declared():
    runtime, extras = _runtime(), _extras()
    owners = _module_owners()
    problems = []
    for module, files in sorted(third_party_imports().items()):
        owned = owners.get(module)
        if owned is None:
            problems.append(f"{module} (imported by {sorted(files)}): no installed distribution")
            continue
        if owned & runtime:
            continue
        in_extras = sorted(
            e for e, names in extras.items() if owned & names and e not in TOOL_EXTRAS
        )
        if not in_extras:
            problems.append(f"{module} ({owned}, imported by {sorted(files)}) is not declared")
            continue
        eager = {f for f, at_load in files.items() if at_load}
        eager = sorted(eager - _loaded_only_on_demand(eager))
        if eager:
            problems.append(
                f"{module} is in the extra {in_extras} but {eager} import it when they load: "
                "import it inside the function that needs it"
            )
    assert not problems, "\n".join(problems)


def test_every_runtime_dependency_is_imported():
    owners = _module_owners()
    imported = set().union(*(owners.get(module, set()) for module in third_party_imports()))
    unused = sorted(_runtime() - imported - set(DECLARED_NOT_IMPORTED))
    assert not unused, f"declared in [project] dependencies, never imported by {SHIPPED}: {unused}"


def test_the_scan_sees_the_imports_it_must():
    """The scan finds known imports, both kinds, with their owners read off the RECORDs."""
    imports = third_party_imports()
    owners = _module_owners()
    assert imports["umsgpack"]["wmm_pin/viz/meshcat_server.py"] is True
    assert imports["matplotlib"]["wmm_pin/viz/figures.py"] is False
    assert owners["pinocchio"] == {"pin"}
    assert owners["zmq"] == {"pyzmq"}
    assert owners["example_robot_data"] == {"example-robot-data-loaders"}


def test_a_module_imported_at_load_by_the_core_is_not_gated():
    """The on-demand rule: physics.plant is reached lazily, physics.options is not."""
    gated = _loaded_only_on_demand({"wmm_pin/physics/plant.py", "wmm_pin/physics/options.py"})
    assert gated == {"wmm_pin/physics/plant.py"}
