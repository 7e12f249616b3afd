"""Compile the soil cells' C kernel (fmu_src/turntrac/quadrature_kernel.c) for the FMUs' platforms.

    python build_native.py            # when a library is missing or older than its source
    python build_native.py --force    # always

The compiler is zig's C compiler from the PyPI package ``ziglang`` (a dependency of this project): one
compiler from the package registry for both platforms the FMU binaries of pythonfmu cover, with no system
compiler needed. The libraries land in ``fmu_src/turntrac/lib/<platform>/`` (not in git), where
``turntrac.native`` loads them with ctypes and from where build_fmu.py ships them inside the FMUs.
The first build for win64 also builds zig's MinGW runtime into zig's cache (about a minute, once).
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGE = HERE / "fmu_src" / "turntrac"
SOURCE = PACKAGE / "quadrature_kernel.c"
LIB_DIR = PACKAGE / "lib"

#: platform folder -> (zig target, library file name, extra flags); the names turntrac.native looks for.
#: Linux: against glibc 2.17 (manylinux2014, as numpy's wheels), so that any host numpy runs on loads it
TARGETS = {
    "linux64": ("x86_64-linux-gnu.2.17", "turntrac_kernels.so", ["-fPIC"]),
    "win64": ("x86_64-windows-gnu", "turntrac_kernels.dll", []),
}
#: strict IEEE arithmetic (no contraction into FMAs, no fast-math), baseline x86-64, no debug information
FLAGS = ["-O2", "-std=c99", "-Wall", "-Werror", "-ffp-contract=off", "-fno-fast-math", "-shared", "-s"]


def library(platform):
    return LIB_DIR / platform / TARGETS[platform][1]


def compile_one(platform):
    """Compile the kernel for ``platform`` (a key of TARGETS) and return the library's path."""
    target, name, extra = TARGETS[platform]
    dest = library(platform)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="build_native_") as tmp:
        out = Path(tmp) / name  # (zig writes an import library and debug files beside a DLL: left behind)
        cmd = [sys.executable, "-m", "ziglang", "cc", "-target", target, *FLAGS, *extra, "-o", str(out), str(SOURCE)]
        if platform == "linux64":
            cmd.append("-lm")
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0 or not out.exists():
            raise RuntimeError(f"compiling {SOURCE.name} for {platform} failed (status {done.returncode}):\n"
                               f"{' '.join(cmd)}\n{done.stdout}{done.stderr}")
        # a new file renamed over the old one, never written into it: a process that has the old library
        # loaded (mapped) keeps it intact (copying into it crashed such a process)
        staged = dest.with_name(dest.name + ".new")
        shutil.copy2(out, staged)
        os.replace(staged, dest)
    return dest


def ensure(force=False, platforms=tuple(TARGETS)):
    """Compile every library of ``platforms`` that is missing or older than the source or this script."""
    newest = max(SOURCE.stat().st_mtime, Path(__file__).stat().st_mtime)
    built = []
    for platform in platforms:
        path = library(platform)
        if force or not path.exists() or path.stat().st_mtime < newest:
            built.append(compile_one(platform))
    return built


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--force", action="store_true", help="compile even when the libraries are up to date")
    args = parser.parse_args(argv)
    try:
        built = ensure(force=args.force)
    except (RuntimeError, OSError) as err:
        print(err, file=sys.stderr)
        return 1
    for path in built:
        print(f"{path}: built")
    if not built:
        print(f"{LIB_DIR}: up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
