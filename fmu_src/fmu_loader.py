"""Load the physics package shipped in an FMU's resources under a module name of its own.

Python imports a module once per process: an FMU that did ``import turntrac`` would run whatever
``turntrac`` the host (or another FMU) imported first. build_fmu.py copies this file into each FMU as
``<slave module>_loader.py`` (a name no other FMU uses); the slave calls :func:`load` to import the
FMU's own copy of the package as ``turntrac_<digest of its files>``, so that the host's copy, another
FMU's copy or an older build never stands in for it.
"""

import contextlib
import hashlib
import importlib
import importlib.util
import os
import sys


_LOADED = {}  # folder -> (package module, names of its submodules): no file is read twice


def load(package="turntrac"):
    """Import ``package`` from the folder of this file (the FMU's resources) and return it."""
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), package)
    if root in _LOADED:
        return _LOADED[root][0]
    digest = hashlib.sha1()
    for name in sorted(os.listdir(root)):
        if name.endswith((".py", ".c")):  # (the C source of the compiled kernel in lib/ too)
            with open(os.path.join(root, name), "rb") as fh:
                digest.update(name.encode() + fh.read())
    alias = f"{package}_{digest.hexdigest()[:12]}"
    names = sorted(n[:-3] for n in os.listdir(root) if n.endswith(".py") and n != "__init__.py")
    if alias not in sys.modules:
        spec = importlib.util.spec_from_file_location(alias, os.path.join(root, "__init__.py"),
                                                      submodule_search_locations=[root])
        module = importlib.util.module_from_spec(spec)
        sys.modules[alias] = module
        try:
            spec.loader.exec_module(module)
            for name in names:
                submodule(module, name)
        except BaseException:
            for k in [k for k in sys.modules if k == alias or k.startswith(alias + ".")]:
                del sys.modules[k]
            raise
    _LOADED[root] = (sys.modules[alias], names)
    return sys.modules[alias]


def submodule(package, name):
    """A submodule of the package loaded by :func:`load`."""
    return importlib.import_module(f"{package.__name__}.{name}")


@contextlib.contextmanager
def private_package(package="turntrac"):
    """Within the block, ``import package`` and ``from package.x import y`` give this FMU's own copy.

    The copy (and every submodule of it) stands in ``sys.modules`` under the plain names only inside the
    block; afterwards the host's modules of that name, if any, are put back.
    """
    module = load(package)
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), package)
    subs = {name: submodule(module, name) for name in _LOADED[root][1]}
    mine = [k for k in sys.modules if k == package or k.startswith(package + ".")]
    saved = {k: sys.modules.pop(k) for k in mine}
    sys.modules[package] = module
    for name, sub in subs.items():
        sys.modules[f"{package}.{name}"] = sub
    try:
        yield module
    finally:
        for k in [k for k in sys.modules if k == package or k.startswith(package + ".")]:
            del sys.modules[k]
        sys.modules.update(saved)
