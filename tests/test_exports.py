"""Every module's ``__all__`` names what it defines, and each package re-exports what its ``__all__`` says.

Per package and subpackage: every name of ``__all__`` resolves (the names a
module ``__getattr__`` loads lazily through a ``_LAZY`` map included), every
public name its ``__init__`` imports from its own modules or lists in
``_LAZY`` is in ``__all__``, and is in the ``__all__`` of the module it
comes from.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import pkgutil
import types
from pathlib import Path

import pytest

PACKAGES = ("reference", "properties", "falsify", "reports")


def _modules() -> list[str]:
    names = []
    for package in PACKAGES:
        root = importlib.import_module(package)
        names.append(package)
        names.extend(info.name for info in pkgutil.walk_packages(root.__path__, prefix=f"{package}.")
                     if not info.name.endswith("__main__"))
    return names


@pytest.mark.parametrize("name", _modules())
def test_all_names_exist_once(name: str) -> None:
    module = importlib.import_module(name)
    exported = getattr(module, "__all__", None)
    if exported is None:
        return
    assert len(exported) == len(set(exported)), [n for n in exported if exported.count(n) > 1]
    missing = [n for n in exported if not hasattr(module, n)]  # a lazy __getattr__ counts
    assert not missing, f"{name}.__all__ names what it does not define: {missing}"


@pytest.mark.parametrize("package", PACKAGES)
def test_each_package_lists_every_public_name_it_imports_from_its_own_modules(package: str) -> None:
    module = importlib.import_module(package)
    exported = set(module.__all__)
    own = [n for n, value in vars(module).items()
           if not n.startswith("_") and not isinstance(value, types.ModuleType)
           and (getattr(inspect.getmodule(value), "__name__", "") or "").startswith(package + ".")]
    unlisted = sorted(set(own) - exported)
    assert not unlisted, f"{package} imports {unlisted} from its modules without listing them in __all__"


def _packages() -> list[str]:
    """Every package and subpackage of PACKAGES."""
    names = []
    for package in PACKAGES:
        root = importlib.import_module(package)
        names.append(package)
        names.extend(info.name for info in pkgutil.walk_packages(root.__path__, prefix=f"{package}.") if info.ispkg)
    return names


def _reexports(package: str) -> dict[str, str]:
    """The public names the package's ``__init__`` takes from its own modules, eagerly
    (``from .module import name``, read from the source) or lazily (its ``_LAZY`` map), and each one's module."""
    module = importlib.import_module(package)
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    names = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            source = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
            for alias in node.names:
                name = alias.asname or alias.name
                if not name.startswith("_") and not isinstance(getattr(module, name, None), types.ModuleType):
                    names[name] = source
    lazy = getattr(module, "_LAZY", None) or {}
    names.update({name: f"{package}.{where}" for name, where in lazy.items()})
    return names


@pytest.mark.parametrize("package", _packages())
def test_a_package_all_and_its_reexports_agree(package: str) -> None:
    module = importlib.import_module(package)
    exported = getattr(module, "__all__", None)
    assert exported is not None, f"{package} has no __all__"
    unresolved = [n for n in exported if not hasattr(module, n)]   # resolves the lazy names too
    assert not unresolved, f"{package}.__all__ names what it does not define: {unresolved}"
    reexports = _reexports(package)
    unlisted = sorted(set(reexports) - set(exported))
    assert not unlisted, f"{package} re-exports {unlisted} without listing them in __all__"
    for name, source in reexports.items():
        value = getattr(module, name)                                   # a lazy name is loaded from its module
        origin = importlib.import_module(source)
        assert getattr(origin, name) is value, f"{package}.{name} is not {source}.{name}"
        assert name in getattr(origin, "__all__", ()), f"{package} re-exports {name}, which {source}.__all__ omits"


@pytest.mark.parametrize("package", [p for p in _packages() if getattr(importlib.import_module(p), "_LAZY", None)])
def test_a_lazy_name_is_not_imported_eagerly_too(package: str) -> None:
    """A name of ``_LAZY`` that the ``__init__`` also imports would load its module with the package."""
    module = importlib.import_module(package)
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    eager = {alias.asname or alias.name for node in tree.body if isinstance(node, ast.ImportFrom) for alias in node.names}
    assert not eager & set(module._LAZY), sorted(eager & set(module._LAZY))


@pytest.mark.parametrize("package", [p for p in _packages() if getattr(importlib.import_module(p), "_LAZY", None)])
def test_no_lazy_name_is_a_module_name_of_its_package(package: str) -> None:
    """Importing a submodule binds its name in the package: a lazy name of the same
    spelling would then be the module, not what ``_LAZY`` promises."""
    module = importlib.import_module(package)
    submodules = {info.name for info in pkgutil.iter_modules(module.__path__)}
    assert not submodules & set(module._LAZY), sorted(submodules & set(module._LAZY))
