"""The compiled kernel (turntrac/quadrature_kernel.c through turntrac.native): the power-law quadrature
against closed forms and its fallbacks by hand, the cells' outputs of linear fields and their bounds, the
grid's motion by hand, the guards before a call, the loading errors and the libraries the FMU carries."""

import ctypes
import math
import zipfile

import numpy as np
import pytest

from turntrac import native
from turntrac.soil_cells import _PowerLawQuadrature


def grid(m, psi, L):
    """Distances of both crawlers as the soil cells lay them out: 0, ψ + jΔξ (j = 0..m-3), L."""
    n = m - 2
    d = np.empty((2, m))
    d[:, 0], d[:, -1] = 0.0, L
    d[:, 1:-1] = np.asarray(psi, dtype=float)[:, None] + np.arange(n) * (L / n)
    return d


def integrate(d, y, cap=math.inf):
    q = _PowerLawQuadrature(d.shape[1])
    q.d[...] = d
    return q(np.ascontiguousarray(y, dtype=float), cap)


@pytest.mark.parametrize("k", [0.3, 1.0, 2.5])
def test_a_pure_power_is_integrated_exactly(k):
    # y = A d^k: every interval's exponent is k, the curvature correction vanishes (equal exponents), and
    # the rule is exact: ∫0^L A d^k dd = A L^(k+1)/(k+1) (closed form), to round-off
    L, A = 3.3, 7.0
    d = grid(42, (0.011, 0.0), L)  # (the second crawler with its first cell at the leading end)
    r = integrate(d, A * d ** k)
    expected = A * L ** (k + 1) / (k + 1)
    assert r[0] == pytest.approx(expected, rel=1e-12)
    assert r[1] == pytest.approx(expected, rel=1e-12)


def test_a_power_reaching_the_cap_inside_an_interval_is_split_there_exactly():
    # min(A d^k, cap), the cap reached at d* = (cap/A)^(1/k) between two cells: the crossing interval is
    # split where its power law crosses, so ∫ = A d*^(k+1)/(k+1) + cap (L - d*) (closed form)
    L, A, k, cap = 3.3, 5.0, 0.7, 4.0
    d = grid(30, (0.05, 0.02), L)
    d_star = (cap / A) ** (1.0 / k)
    assert not np.any(np.isclose(d, d_star))  # (inside an interval)
    r = integrate(d, A * d ** k, cap)
    expected = A * d_star ** (k + 1) / (k + 1) + cap * (L - d_star)
    assert r[0] == pytest.approx(expected, rel=1e-12)
    assert r[1] == pytest.approx(expected, rel=1e-12)


def test_a_sum_of_powers_converges_at_third_order_or_better():
    # y = d + d^3 (two powers, as Eq 2 along steadily moving soil): ∫0^L = L^2/2 + L^4/4. With the curvature
    # correction the error falls like N^-3 or faster, by 8 or more per doubling of the cells (measured 8.8 to
    # 10.2; the test asks > 7); the plain power-law rule, N^-2, would give 4
    L = 3.3
    expected = L ** 2 / 2 + L ** 4 / 4
    errors = []
    for n in (25, 50, 100, 200):
        d = grid(n + 2, (0.3 * L / n, 0.7 * L / n), L)
        errors.append(abs(integrate(d, d + d ** 3)[0] / expected - 1.0))
    for a, b in zip(errors, errors[1:]):
        assert a / b > 7.0, errors


def test_a_zero_inside_the_profile_falls_back_to_the_trapezoid_rule():
    # y = 0 up to the cell at d1, then y2 (constant): the interval (d1, d2) has y = 0 at its start, where a
    # power law would need k = ∞ and give 0; the trapezoid rule gives y2 (d2 - d1)/2 there, the constant
    # y2 exactly after it. By hand: y2 (d2 - d1)/2 + y2 (L - d2)
    L, n, y2 = 3.0, 10, 2.0
    d = grid(n + 2, (0.1, 0.1), L)
    y = np.where(d > d[0, 3] * 1.0000001, y2, 0.0)  # zero at the leading end and the first three cells
    d1, d2 = d[0, 3], d[0, 4]
    r = integrate(d, y)
    expected = y2 * (d2 - d1) / 2 + y2 * (L - d2)
    assert r[0] == pytest.approx(expected, rel=1e-14)
    assert r[1] == pytest.approx(expected, rel=1e-14)


def test_a_profile_of_zeros_integrates_to_zero():
    # soil just loaded and not yet sheared: τ = 0 everywhere (every exponent 0/0), by hand 0
    d = grid(12, (0.1, 0.0), 3.3)
    assert integrate(d, np.zeros_like(d)) == (0.0, 0.0)


def test_the_integrand_must_be_the_contiguous_float_array_of_the_grid():
    q = _PowerLawQuadrature(12)
    with pytest.raises(ValueError, match=r"shape \(2, 12\)"):
        q(np.zeros((2, 11)))
    with pytest.raises(ValueError, match="C-contiguous float64"):
        q(np.zeros((2, 24))[:, ::2])


def test_a_missing_library_is_an_import_error_that_says_how_to_build_it(tmp_path):
    path = tmp_path / "missing.so"
    with pytest.raises(ImportError, match=r"missing\.so is missing: build it with 'python build_native\.py'"):
        native.load(str(path))


def test_a_platform_without_a_library_is_named(tmp_path):
    with pytest.raises(ImportError, match="not for darwin arm64"):
        native.library_path("darwin", "arm64")
    assert native.library_path("win32", "AMD64").endswith("turntrac_kernels.dll")


def test_the_fmu_carries_the_kernel_for_both_platforms_of_its_binaries(fmu_path):
    # pythonfmu ships linux64 and win64 binaries; the package in the resources needs the kernel for each,
    # and the Windows library exports the function turntrac.native binds (by name in its export table)
    with zipfile.ZipFile(fmu_path) as z:
        names = set(z.namelist())
        platforms = {n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") == 2}
        for folder, file in native.LIBRARIES.values():
            assert f"resources/turntrac/lib/{folder}/{file}" in names
        assert platforms == {folder for folder, _ in native.LIBRARIES.values()}
        dll = z.read("resources/turntrac/lib/win64/turntrac_kernels.dll")
    assert {"turntrac_powerlaw_quadrature", "turntrac_cell_outputs", "turntrac_advance_grid"} <= pe_exports(dll)


def pe_exports(image):
    """Names in the export table of a PE32+ image (the layout of Microsoft's PE/COFF specification)."""
    import struct

    assert image[:2] == b"MZ"
    pe = struct.unpack_from("<I", image, 0x3C)[0]
    assert image[pe:pe + 4] == b"PE\0\0"
    _, n_sections, _, _, _, optional_size, _ = struct.unpack_from("<HHIIIHH", image, pe + 4)  # COFF header
    optional = pe + 24
    assert struct.unpack_from("<H", image, optional)[0] == 0x20B  # PE32+
    export_rva = struct.unpack_from("<I", image, optional + 112)[0]  # data directory 0: the export table
    sections = [struct.unpack_from("<IIII", image, optional + optional_size + 40 * k + 8)
                for k in range(n_sections)]  # (virtual size, virtual address, raw size, raw pointer)

    def offset(rva):
        for size, address, raw_size, raw in sections:
            if address <= rva < address + max(size, raw_size):
                return raw + rva - address
        raise ValueError(f"RVA {rva:#x} outside every section")

    n_names, _, names_rva = struct.unpack_from("<III", image, offset(export_rva) + 24)
    names = set()
    for k in range(n_names):
        at = offset(struct.unpack_from("<I", image, offset(names_rva) + 4 * k)[0])
        names.add(image[at:image.index(b"\0", at)].decode())
    return names


def cell_outputs(psi, L, n, z, q=None, tau=None, z_min=0.0, cap=math.inf):
    """turntrac_cell_outputs on plain arrays: (mean, rut, q at the trailing end, ∫τ), each per crawler."""
    m = n + 2
    quad = _PowerLawQuadrature(m)
    quad.d[...] = grid(m, psi, L)
    psi = np.ascontiguousarray(psi, dtype=float)
    arrays = [np.ascontiguousarray(a, dtype=float) if a is not None else None for a in (z, q, tau)]
    out = np.full(8, np.nan)
    z, q, tau = arrays
    args = native.CellArguments(m=m, with_q=q is not None, with_tau=tau is not None, dxi=L / n, L=L, z_min=z_min,
                                cap=cap, psi=psi.ctypes.data, z=z.ctypes.data, q=None if q is None else q.ctypes.data,
                                tau=None if tau is None else tau.ctypes.data, d=quad.d.ctypes.data,
                                weight=quad.weight.ctypes.data, work=quad.work.ctypes.data, out=out.ctypes.data)
    native.cell_outputs(ctypes.addressof(args))
    return out[0:2], out[2:4], out[4:6], out[6:8], tau


def test_cell_outputs_of_linear_fields_are_exact():
    # z = a + c d and q = e d on the grid (the trailing-end column left as garbage: it is not read): the
    # trapezoid rule is exact for a line, mean = a + c L/2, and the extrapolation to the trailing end too,
    # z(L) = a + c L, q(L) = e L (hand computation); τ = d² (a pure power, exact): ∫ = L³/3
    L, n, a, c, e = 3.3, 40, 0.01, 0.002, 0.3
    psi = (0.03, 0.0)
    d = grid(n + 2, psi, L)
    z, q, tau = a + c * d, e * d, d ** 2
    z[:, -1] = q[:, -1] = tau[:, -1] = 1e9
    mean, rut, q_end, r, tau_after = cell_outputs(psi, L, n, z, q, tau)
    np.testing.assert_allclose(mean, a + c * L / 2, rtol=1e-13)
    np.testing.assert_allclose(rut, a + c * L, rtol=1e-13)
    np.testing.assert_allclose(q_end, e * L, rtol=1e-13)
    # τ at the trailing end: the line through the last two cells, (Δξ - ψ)/Δξ cells beyond the last
    w = 1.0 - np.asarray(psi) / (L / n)
    np.testing.assert_allclose(tau_after[:, -1], d[:, -2] ** 2 + (d[:, -2] ** 2 - d[:, -3] ** 2) * w, rtol=1e-13)
    # ∫τ: exact but in the last interval, whose end value misses L² by Δξ² (n² - 2 against n²: 2/n² relative)
    # over a width of at most Δξ: O(Δξ³), below 1e-4 of L³/3 here
    np.testing.assert_allclose(r, L ** 3 / 3, rtol=1e-4)


def test_cell_outputs_keep_each_extrapolation_within_its_bound():
    # a profile falling steeply to the trailing end (as after a reversal) would be extrapolated below its
    # bound: z to z_min, q and τ to 0 (by hand: the line through the last two cells reaches -1 there)
    L, n = 3.0, 10
    psi = (0.0, 0.0)  # the trailing end one cell beyond the last: the line gives 2 z_n - z_(n-1)
    z = np.ones((2, n + 2))
    z[:, n - 1], z[:, n] = 3.0, 1.0
    mean, rut, q_end, r, tau_after = cell_outputs(psi, L, n, z, q=z, tau=z.copy(), z_min=0.5)
    np.testing.assert_array_equal(rut, 0.5)
    np.testing.assert_array_equal(q_end, 0.0)
    np.testing.assert_array_equal(tau_after[:, -1], 0.0)


def test_cell_outputs_leave_what_they_were_not_asked_for():
    # q and τ NULL (the consistent reading's sinkage, the as-printed resistance): those outputs untouched
    z = np.ones((2, 12))
    _, _, q_end, r, _ = cell_outputs((0.1, 0.1), 3.3, 10, z)
    assert np.all(np.isnan(q_end)) and np.all(np.isnan(r))


def advance_grid(f, psi, lead, dt, u, dxi):
    """turntrac_advance_grid on plain arrays (changed in place); returns the cells entered per crawler."""
    n = f.shape[2] - 2
    args = native.GridArguments(n=n, dt=dt, dxi=dxi, u0=u[0], u1=u[1], f=f.ctypes.data, psi=psi.ctypes.data,
                                lead=lead.ctypes.data)
    native.advance_grid(ctypes.addressof(args))
    return args.entered0, args.entered1


def test_the_grid_moves_by_whole_cells_and_keeps_the_remainder_as_its_offset():
    # by hand, Δξ = 0.5 m, 6 cells labelled 1..6 in every field: the left crawler moves 1.3 m from ψ = 0.1 m:
    # ψ + 1.3 = 1.4 = 2 Δξ + 0.4, so two cells enter (the labels move two places, 1..4 -> columns 3..6) and
    # ψ = 0.4; the right crawler stands: only its age grows. Age + dt everywhere, shear + |u| dt on the left;
    # the leading-end point of the moving crawler is fresh (0)
    n, dxi, dt = 6, 0.5, 2.0
    f = np.zeros((4, 2, n + 2))
    f[:, :, 1:-1] = np.arange(1.0, n + 1)
    f[:, :, 0], f[:, :, -1] = 9.0, 7.0
    psi, lead = np.array([0.1, 0.2]), np.ones(2)
    entered = advance_grid(f, psi, lead, dt, (0.65, 0.0), dxi)
    assert entered == (2, 0)
    assert psi[0] == pytest.approx(0.4, abs=1e-15) and psi[1] == 0.2
    np.testing.assert_array_equal(f[0, 0, 3:7], [1, 2, 3, 4])             # (zk: shifted, not changed)
    np.testing.assert_array_equal(f[1, 0, 3:7], np.array([1, 2, 3, 4]) + dt)  # (age: shifted after + dt)
    np.testing.assert_array_equal(f[2, 0, 3:7], np.array([1, 2, 3, 4]) + 0.65 * dt)
    np.testing.assert_array_equal(f[:, 0, 0], 0.0)
    np.testing.assert_array_equal(f[1, 1, 1:-1], np.arange(1.0, n + 1) + dt)  # at rest: age only
    np.testing.assert_array_equal(f[2, 1, 1:-1], np.arange(1.0, n + 1))
    np.testing.assert_array_equal(f[0, 1, 0], 9.0)


def test_a_reversal_flips_the_cells_and_mirrors_the_offset():
    # by hand: the crawler led at the front (+1) and now moves backwards by 0.1 m, less than a cell: the cells'
    # order flips (6..1), ψ -> Δξ - ψ = 0.5 - 0.1 = 0.4, then + 0.1 = 0.5 = one grid line: one cell enters,
    # ψ = 0, and the leading end is the rear (-1)
    n, dxi = 6, 0.5
    f = np.zeros((4, 2, n + 2))
    f[0, :, 1:-1] = np.arange(1.0, n + 1)
    psi, lead = np.array([0.1, 0.1]), np.ones(2)
    entered = advance_grid(f, psi, lead, 1.0, (-0.1, 0.0), dxi)
    assert entered == (1, 0) and lead.tolist() == [-1.0, 1.0]
    assert psi[0] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_array_equal(f[0, 0, 2:7], [6, 5, 4, 3, 2])


def test_a_step_over_more_than_the_contact_length_renews_every_cell():
    # ψ + |u| dt = 0 + 10 m over a grid of 3 m: every cell is fresh soil (entered = n), ψ = 10 mod 0.5 = 0
    n, dxi = 6, 0.5
    f = np.ones((4, 2, n + 2))
    psi, lead = np.zeros(2), np.ones(2)
    assert advance_grid(f, psi, lead, 10.0, (1.0, 1.0), dxi) == (n, n)
    assert psi.tolist() == [0.0, 0.0]


def test_an_fmu_without_its_kernel_refuses_to_instantiate_with_the_reason(fmu_path, tmp_path):
    # a broken FMU (its linux64 library removed) must not take the host down: fmi2Instantiate fails, the
    # message names the missing library, and the host process carries on (a child process here, so that
    # nothing of the failed instance stays in this one)
    import subprocess
    import sys

    broken = tmp_path / "TerrainTrack.fmu"
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            if not item.filename.endswith("lib/linux64/turntrac_kernels.so"):
                dst.writestr(item, src.read(item))
    script = f"""
import shutil
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description({str(broken)!r})
d = extract({str(broken)!r})
try:
    FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="TerrainTrack", instanceName="x").instantiate(loggingOn=True)
    print("INSTANTIATED")
except Exception as err:
    print("REFUSED", err)
shutil.rmtree(d)
print("HOST ALIVE")
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    out = done.stdout + done.stderr
    assert done.returncode == 0, out
    assert "REFUSED" in out and "HOST ALIVE" in out and "INSTANTIATED" not in out
    assert "turntrac_kernels.so is missing" in out


def test_the_kernel_is_only_given_arrays_of_the_shapes_it_reads():
    # the C code trusts the addresses it is given: the Python side refuses anything else before a call
    from turntrac.soil_cells import SoilCells

    with pytest.raises(ValueError, match=r"m = 3 columns per crawler is outside its valid range \[4, inf\)"):
        _PowerLawQuadrature(3)
    cells = SoilCells(10, 3.3)
    cells.psi = np.zeros(2, dtype=np.float32)
    with pytest.raises(TypeError, match="psi must be a C-contiguous float64 array of shape"):
        cells.outputs((1.0, 1.0), 3e4, 1.0, None, None)


def test_the_linux_library_needs_no_glibc_newer_than_numpys_wheels():
    # build_native.py links against glibc 2.17 (manylinux2014, numpy's wheels): the versions the library
    # asks for are named in its dynamic string table; a default zig (or gcc) build asks for GLIBC_2.29 (exp, log)
    import re

    image = open(native.library_path("linux", "x86_64"), "rb").read()
    versions = {tuple(map(int, v)) for v in re.findall(rb"GLIBC_(\d+)\.(\d+)", image)}
    assert versions and max(versions) <= (2, 17), sorted(versions)
