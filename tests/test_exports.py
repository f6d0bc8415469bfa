"""Every module's ``__all__`` names what it defines, and each package re-exports what its ``__all__`` says."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import types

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
