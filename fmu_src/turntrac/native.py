"""The soil cells' compiled kernel (``quadrature_kernel.c``: the numerics of their outputs), loaded with
ctypes: standard library only.

``build_native.py`` compiles it into ``lib/<platform>/`` beside this file (the FMUs carry that folder in
their copy of the package), for the platforms of pythonfmu's binaries: linux64 and win64. The library is
plain C with no Python API, so it runs in whatever Python the host has. A missing library is an
ImportError that says how to build it.
"""

import ctypes
import os
import platform
import sys

#: (sys.platform, platform.machine()) -> (folder, file) of the library, as build_native.py writes them
LIBRARIES = {
    ("linux", "x86_64"): ("linux64", "turntrac_kernels.so"),
    ("win32", "AMD64"): ("win64", "turntrac_kernels.dll"),
}
LIB_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib")


def library_path(system=None, machine=None):
    """Path of the library for this platform (or the one given); ImportError on a platform without one."""
    key = (sys.platform if system is None else system, platform.machine() if machine is None else machine)
    if key not in LIBRARIES:
        raise ImportError(f"turntrac's compiled kernel exists for {', '.join(f'{s} {m}' for s, m in LIBRARIES)}, "
                          f"not for {key[0]} {key[1]}")
    return os.path.join(LIB_DIR, *LIBRARIES[key])


def load(path=None):
    """The kernel's functions, with their signatures, from ``path`` (default: this platform's library):
    (powerlaw_quadrature, cell_outputs)."""
    path = library_path() if path is None else path
    if not os.path.isfile(path):
        raise ImportError(f"turntrac's compiled kernel {path} is missing: build it with "
                          f"'python build_native.py' (make setup, make test and build_fmu.py do)")
    try:
        lib = ctypes.CDLL(path)
    except OSError as err:
        raise ImportError(f"turntrac's compiled kernel {path} cannot be loaded: {err}") from err
    p, i, x = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    signatures = {
        "turntrac_powerlaw_quadrature": [i, p, p, x, p, p, p],  # m, d, y, cap, weight, work, out
        # m, psi, dxi, L, z_min, z, q, tau, cap, d, weight, work, out
        "turntrac_cell_outputs": [i, p, x, x, x, p, p, p, x, p, p, p, p],
    }
    functions = []
    for name, argtypes in signatures.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = None, argtypes
        functions.append(fn)
    return functions


#: turntrac_powerlaw_quadrature(m, d, y, cap, weight, work, out) and turntrac_cell_outputs(m, psi, dxi, L,
#: z_min, z, q, tau, cap, d, weight, work, out): see quadrature_kernel.c (pointers as integers, or None)
powerlaw_quadrature, cell_outputs = load()
