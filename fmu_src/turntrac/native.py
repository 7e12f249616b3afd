"""The soil cells' compiled kernel (``quadrature_kernel.c``: the numerics of their grid and of their
outputs), loaded with ctypes: standard library only.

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
    (powerlaw_quadrature, cell_outputs, advance_grid)."""
    path = library_path() if path is None else path
    if not os.path.isfile(path):
        raise ImportError(f"turntrac's compiled kernel {path} is missing: build it with "
                          f"'python build_native.py' (make setup, make test and build_fmu.py do)")
    try:
        lib = ctypes.CDLL(path)
    except OSError as err:
        raise ImportError(f"turntrac's compiled kernel {path} cannot be loaded: {err}") from err
    p, i, x = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    quadrature = lib.turntrac_powerlaw_quadrature
    quadrature.restype, quadrature.argtypes = None, [i, p, p, x, p, p, p]  # m, d, y, cap, weight, work, out
    outputs = lib.turntrac_cell_outputs
    outputs.restype, outputs.argtypes = None, [p]  # the address of a CellArguments
    grid = lib.turntrac_advance_grid
    grid.restype, grid.argtypes = None, [p]  # the address of a GridArguments
    return quadrature, outputs, grid


class CellArguments(ctypes.Structure):
    """The arguments of turntrac_cell_outputs (struct turntrac_cells of quadrature_kernel.c, field by field)."""

    _fields_ = [("m", ctypes.c_int), ("with_q", ctypes.c_int), ("with_tau", ctypes.c_int),
                ("dxi", ctypes.c_double), ("L", ctypes.c_double), ("z_min", ctypes.c_double),
                ("cap", ctypes.c_double), ("psi", ctypes.c_void_p), ("z", ctypes.c_void_p), ("q", ctypes.c_void_p),
                ("tau", ctypes.c_void_p), ("d", ctypes.c_void_p), ("weight", ctypes.c_void_p),
                ("work", ctypes.c_void_p), ("out", ctypes.c_void_p)]


class GridArguments(ctypes.Structure):
    """The arguments of turntrac_advance_grid (struct turntrac_grid of quadrature_kernel.c, field by field)."""

    _fields_ = [("n", ctypes.c_int), ("entered0", ctypes.c_int), ("entered1", ctypes.c_int),
                ("dt", ctypes.c_double), ("dxi", ctypes.c_double), ("u0", ctypes.c_double), ("u1", ctypes.c_double),
                ("f", ctypes.c_void_p), ("psi", ctypes.c_void_p), ("lead", ctypes.c_void_p)]


#: turntrac_powerlaw_quadrature(m, d, y, cap, weight, work, out), turntrac_cell_outputs(address of a
#: CellArguments) and turntrac_advance_grid(address of a GridArguments): see quadrature_kernel.c (pointers
#: as integers)
powerlaw_quadrature, cell_outputs, advance_grid = load()
