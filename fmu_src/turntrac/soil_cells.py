"""Contact-time state: soil cells under each crawler (SPEC §10).

Under each crawler the soil is sampled at material points ("cells") on a grid that moves with the soil:
at distances d_j = ψ + jΔξ behind the crawler's leading end (the front end ξ = 0 when it moves forward,
the rear end ξ = L when it reverses), j = 0..N-1, Δξ = L/N, 0 ≤ ψ ≤ Δξ. Each cell carries

* ``zk``    Kelvin displacement [m]: T ż_k + z_k = σ/Ẽ2, σ = W/(2bL), T = η̃/Ẽ2 (Eq 1; the as-printed
            reading uses the exponent of Eq 7, T = η̃/Ẽ1);
* ``age``   time under load [s] (the t of Eqs 1-2);
* ``shear`` shear displacement [m] (ds/dt = |u|);
* ``q``     ∫ z dt [m·s] (the sinkage of Eq 7 as printed; kept in the as-printed reading only);

and the total sinkage is z = σ/Ẽ1 + z_k (the Hooke spring follows the load at once).

Update over a step Δ with constant crawler ground speed u and load σ (semi-Lagrangian): every cell
keeps its identity and is advanced exactly (exponential creep, age + Δ, shear + |u|Δ, q by its exact
integral); the grid offset moves by |u|Δ, and whenever it crosses a grid line the arrays shift by whole
cells: cells that pass the trailing end leave, and fresh soil enters at the leading end with the state
it has at its exact entry time. When a crawler reverses, its leading end changes sides: the order of its
cells is flipped (ψ -> Δξ - ψ) and fresh soil enters at the other end. The state itself is never
interpolated, so the update is exact for any step, and the result does not depend on how a history of
piecewise-constant inputs is cut into steps. Interpolation enters only the outputs, as the quadrature
over the contact length.

Storage, per crawler, from the leading end: column 0 is the material point at the leading end (fresh
while the crawler moves, creeping in place while it stands), columns 1..N the cells, column N+1 the
trailing end, at most Δξ beyond the last cell: the outputs extrapolate z, τ (and q) there linearly from
the last two cells, a change of contact length the fields.
"""

import ctypes
import math

import numpy as np

from .resistance import shear_stress
from .sinkage import _phi, kelvin_time
from .native import CellArguments, GridArguments, advance_grid, cell_outputs, powerlaw_quadrature
from .xp import namespace

#: Default number of cells per crawler (from the convergence study in tests/test_soil_state.py: the
#: steady outputs are reproduced within 1e-4 relative at this count; measured 2.4e-5).
N_CELLS = 100

#: Age [s] given to the cells of a crawler at rest when the state starts as the steady state (the
#: steady formulas take the t -> ∞ limit; a finite age keeps t^(-M)·s finite). e^(-1e12/T) = 0.
AGE_AT_REST = 1e12

ZK, AGE, SHEAR, Q = range(4)


def fresh_fields(age, speed, sigma, soil, T):
    """Fields of soil loaded by σ for ``age`` seconds while sheared at ``speed`` (exact, Eq 1)."""
    x = age / T
    zk = (sigma / soil.E2_tilde) * -namespace(x).expm1(-x)
    q = (sigma / soil.E1_tilde) * age + (sigma / soil.E2_tilde) * T * _phi(x)
    return zk, age, speed * age, q


class _PowerLawQuadrature:
    """∫ min(y, cap) dd along the rows of ``y`` (2, M), with y interpolated by a power law y ∝ d^k in each
    interval, over the distances ``d`` (2, M) behind the leading end held in its work array ``self.d``.

    ``d`` starts at 0 (the leading end, where y = 0). The shear law (Eq 2) under steadily moving soil is
    a sum of powers of d (s = d, t = d/u), so this rule is exact where one power dominates and, with the
    curvature correction of each interval from its neighbours' exponents, of higher order elsewhere (the
    convergence study: about N^-3 overall), where the trapezoid rule would be first-order near the leading end
    of a slow crawler (τ rises from 0 to the cap within a cell or two) and would ripple as the cap's kink
    moves through the grid. An interval in which y crosses the cap is split where its interpolant crosses.
    An interval from d = 0 (where y = 0: the first, and the second too when the first cell lies at the
    leading end, ψ = 0) takes the exponent of the next; intervals where a power law does not fit otherwise
    (y = 0 at an end, k <= -0.9) fall back to the trapezoid rule (a power law through y = 0 at d > 0 would
    need k = ∞ and give 0).

    The curvature correction: where log D (D = d·min(y, cap)) is not linear in log d, its chord misses it by
    about -(c/2)(λ - λ0)(λ1 - λ) (λ = log d, c the second derivative), and the interval's integral by
    -c h²/12 relative (h its width in λ); c ≈ (k_(j+1) - k_(j-1))/(2h), so each interval loses
    (k_(j+1) - k_(j-1))·h/24 of its integral. This makes the rule fourth-order where D is smooth (the
    error of the plain rule has the same sign in every interval). It is left out in the first three
    intervals of each crawler (their exponents are copied, or their widths in log d are large), the last
    two (the last, to the trailing end, may be as short as round-off, its exponent anything), beside a
    cap crossing (the kink of min(y, cap)) or a trapezoid interval, and for a crawler whose correction
    is not finite.

    The rule runs in the compiled kernel ``quadrature_kernel.c`` (:mod:`turntrac.native`): one call, where
    it took some twenty numpy calls on these few hundred numbers, whose cost was the calls. A step of the
    soil cells reaches it inside turntrac_cell_outputs (:meth:`SoilCells.outputs`), with this object's
    buffers; calling the object runs the rule alone.
    """

    def __init__(self, m):
        if not m >= 4:  # (the kernel reads three intervals of each crawler from its leading end)
            raise ValueError(f"m = {m!r} columns per crawler is outside its valid range [4, inf)")
        self.m = m
        self.d = np.zeros((2, m))
        # the curvature correction's weight of each interval of both crawlers as one run of columns (the
        # pair of columns across the crawlers, m - 1 and m, is not an interval): 1/24, or 0 where it does not apply
        self.weight = weight = np.full(2 * m - 1, 1.0 / 24.0)
        weight[[0, 1, 2, m - 3, m - 2, m - 1, m, m + 1, m + 2, 2 * m - 3, 2 * m - 2]] = 0.0
        self.work = np.empty(10 * m)
        self.out = (ctypes.c_double * 2)()
        self._args = (m, self.d.ctypes.data, self.weight.ctypes.data, self.work.ctypes.data,
                      ctypes.addressof(self.out))
        self._y = self._y_address = None

    def __call__(self, y, cap=math.inf):
        """The integrals of both rows (two floats), with ``self.d`` holding the distances."""
        if y is not self._y:  # (the caller passes the same work array every step: its address is taken once)
            if y.shape != (2, self.m) or y.dtype != np.float64 or not y.flags.c_contiguous:
                raise ValueError(f"y must be a C-contiguous float64 array of shape (2, {self.m}), "
                                 f"not {y.dtype} {y.shape}")
            self._y, self._y_address = y, y.ctypes.data
        m, d, weight, work, out = self._args
        powerlaw_quadrature(m, d, self._y_address, cap, weight, work, out)
        out = self.out
        return out[0], out[1]


class _Workspace:
    """Work arrays of one :class:`SoilCells`, views into them and into its state, and the compiled kernel's
    arguments (addresses of these arrays), made once per state arrays and contact length (a numpy view
    costs about as much as a small ufunc call)."""

    def __init__(self, cells):
        n, m, f = cells.n, cells.n + 2, cells.f
        # the compiled kernel takes the addresses of these arrays as C doubles of these shapes
        for name, array, shape in (("f", f, (4, 2, m)), ("psi", cells.psi, (2,)), ("lead", cells.lead, (2,))):
            if array.dtype != np.float64 or array.shape != shape or not array.flags.c_contiguous:
                raise TypeError(f"the soil cells' {name} must be a C-contiguous float64 array of shape {shape}, "
                                f"not {array.dtype} {array.shape}")
        self.f, self.psi, self.lead, self.L = f, cells.psi, cells.lead, cells.L
        self.dxi = cells.L / n
        self.zk, self.q, self.age, self.shear = f[ZK], f[Q], f[AGE], f[SHEAR]
        # the arguments of the compiled kernel's turntrac_advance_grid (dt and the speeds set for each call)
        self.grid_args = GridArguments(n=n, dxi=self.dxi, f=f.ctypes.data, psi=cells.psi.ctypes.data,
                                       lead=cells.lead.ctypes.data)
        self.grid_address = ctypes.addressof(self.grid_args)
        # sinkage and Eq (2)
        self.z = np.empty((2, m))
        self.eq2 = (np.empty((2, m)), np.empty((2, m)), np.empty((2, m)))
        # distances behind the leading end, in the quadrature's work array: 0, ψ + jΔξ, L
        self.quadrature = _PowerLawQuadrature(m)
        self.d = self.quadrature.d
        self.d[:, -1] = cells.L
        self.d_cells = self.d[:, 1:-1]
        self.psi_column = cells.psi[:, None]
        self.grid = np.arange(n) * self.dxi
        # the arguments of the compiled kernel's turntrac_cell_outputs (the addresses stay while these arrays
        # do; z_min, cap and what to compute are set for each call)
        quad, self.out = self.quadrature, (ctypes.c_double * 8)()
        self.kernel = CellArguments(m=m, dxi=self.dxi, L=cells.L, psi=cells.psi.ctypes.data, z=self.z.ctypes.data,
                                    q=self.q.ctypes.data, tau=self.eq2[0].ctypes.data, d=quad.d.ctypes.data,
                                    weight=quad.weight.ctypes.data, work=quad.work.ctypes.data,
                                    out=ctypes.addressof(self.out))
        self.kernel_address = ctypes.addressof(self.kernel)

    def distances(self):
        """The distances (2, N+2) for the current ψ, in the quadrature's work array."""
        np.add(self.psi_column, self.grid, self.d_cells)
        return self.d


class SoilCells:
    """Soil-cell state of both crawlers (row 0 = left, 1 = right). Pure numpy, no Python loop over cells."""

    def __init__(self, n_cells, L):
        n = int(n_cells)
        if n < 2:
            raise ValueError(f"n_cells = {n_cells!r} is outside its valid range [2, inf)")
        self.n = n
        self.L = float(L)
        self.f = np.zeros((4, 2, n + 2))  # [ZK, AGE, SHEAR, Q] x crawler x (leading end, cells, trailing end)
        self.psi = np.zeros(2)            # distance of cell 0 behind the leading end [m]
        self.lead = np.ones(2)            # +1: leading end at ξ = 0 (moving forward), -1: at ξ = L
        self._ws = None                   # the _Workspace of f, psi and L (made when first needed)
        self._saved = None                # arrays of checkpoint()

    @property
    def dxi(self):
        return self.L / self.n

    def _workspace(self):
        ws = self._ws
        if ws is None or ws.f is not self.f or ws.psi is not self.psi or ws.lead is not self.lead or ws.L != self.L:
            ws = self._ws = _Workspace(self)
        return ws

    def distances(self):
        """Distances behind the leading end (2, N+2): 0, the cells, L."""
        return self._workspace().distances().copy()

    def positions(self):
        """Cell positions ξ from the front end (2, N) and their fields (4, 2, N), in the order of ξ."""
        d = self.distances()[:, 1:-1]
        cells = self.f[:, :, 1:-1]
        fwd = self.lead > 0
        xi = np.where(fwd[:, None], d, self.L - d[:, ::-1])
        return xi, np.where(fwd[None, :, None], cells, cells[:, :, ::-1])

    # --- initial states -------------------------------------------------------------------------
    @classmethod
    def undisturbed(cls, n_cells, L):
        """Soil just loaded: every cell fresh (age 0), as if the vehicle had been set down at t = 0."""
        return cls(n_cells, L)

    @classmethod
    def steady(cls, n_cells, L, u, sigma, soil, reading):
        """The steady state of constant crawler speeds ``u`` (2,) [m/s] and load σ [Pa] (SPEC §10).

        A cell at distance d behind the leading end has been loaded for d/|u|; under a crawler at rest
        for the reading's longest contact time (the t -> ∞ limit in the consistent reading).
        """
        self = cls(n_cells, L)
        u = np.asarray(u, dtype=float)
        self.lead = np.where(u < 0.0, -1.0, 1.0)
        d = self.distances()[:, :-1]
        speed = np.abs(u)[:, None]
        rest = min(reading.max_contact_time, AGE_AT_REST)
        age = np.where(speed > 0.0, d / np.where(speed > 0.0, speed, 1.0), rest)
        zk, age, _, q = fresh_fields(age, speed, sigma, soil, kelvin_time(soil, reading))
        f = self.f[:, :, :-1]
        f[ZK], f[AGE], f[SHEAR], f[Q] = zk, age, d, q
        f[SHEAR, :, 0] = 0.0  # the leading-end point has not been sheared
        return self

    # --- time step --------------------------------------------------------------------------------
    def advance(self, dt, u, sigma, soil, reading):
        """Advance the state by ``dt`` [s] at constant crawler speeds ``u`` (2,) [m/s] and load σ [Pa]."""
        if dt <= 0.0:
            return
        ws = self._workspace()
        T = kelvin_time(soil, reading)
        zk_eq = sigma / soil.E2_tilde
        decay, gain = math.exp(-dt / T), -math.expm1(-dt / T)  # e^(-dt/T), 1 - e^(-dt/T)
        zk = ws.zk  # whole rows (contiguous); the outputs do not read the trailing-end column (they
        # extrapolate there from the last two cells), and a remap refills it
        if reading.sinkage == "time_integral":
            ws.q += (sigma / soil.E1_tilde + zk_eq) * dt + (zk - zk_eq) * (T * gain)
        # exact Kelvin creep (Eq 1) for a load held over dt, zk_eq + (zk - zk_eq) e^(-dt/T), written as
        # zk e^(-dt/T) + zk_eq (1 - e^(-dt/T)): no cancellation in the young cells, where zk << zk_eq
        zk *= decay
        zk += zk_eq * gain
        # the grid, in the compiled kernel: age + dt, shear + |u| dt, fresh soil at the leading end of a moving
        # crawler, reversals, the offsets ψ and the shifts by the grid lines crossed (a crawler at rest is
        # not sheared: its cells creep in place)
        uf = float(u[0]), float(u[1])
        grid = ws.grid_args
        grid.dt, grid.u0, grid.u1 = dt, uf[0], uf[1]
        advance_grid(ws.grid_address)
        # the cells that entered at the leading end: fresh soil at its exact entry time (Eq 1)
        k0, k1 = grid.entered0, grid.entered1
        if k0:
            self._enter(0, k0, self.psi.item(0), abs(uf[0]), sigma, soil, T)
        if k1:
            self._enter(1, k1, self.psi.item(1), abs(uf[1]), sigma, soil, T)

    def _enter(self, c, k, psi_c, speed, sigma, soil, T):
        """Fill the first ``k`` (1..N) cells of crawler ``c`` with fresh soil at its entry time (the distance
        behind the leading end over the speed), after the kernel shifted the cells by ``k`` places."""
        f, dxi = self.f, self.L / self.n
        if k <= 4:  # a few entrants (usually one): scalar math is cheaper than numpy here
            col = 1
            for j in range(k):
                f[ZK, c, col], f[AGE, c, col], f[SHEAR, c, col], f[Q, c, col] = fresh_fields(
                    (psi_c + j * dxi) / speed, speed, sigma, soil, T)
                col += 1
        else:
            f[:, c, 1:k + 1] = fresh_fields((psi_c + np.arange(k) * dxi) / speed, speed, sigma, soil, T)

    # --- outputs ----------------------------------------------------------------------------------
    def outputs(self, u, sigma, b, soil, reading):
        """Per crawler (lists of 2 floats): the reading's sinkage Z, the mean sinkage, the rut depth and
        the magnitude of the motion resistance from the cells (consistent reading; 0 for a crawler at
        rest; None in the as-printed reading, whose resistance depends on the vehicle speed only).

        At the trailing end, Δξ - ψ beyond the last cell, the sinkage z, the shear stress τ (and q) are
        extrapolated linearly from the last two cells (for τ this differs from Eq 2 of extrapolated
        fields by O(Δξ²) over an interval of at most Δξ: O(Δξ³) in the resistance), each kept within
        its field's bounds (z >= σ/Ẽ1, q >= 0, τ >= 0: a profile that falls steeply towards the trailing
        end, as after a reversal, would overshoot them). The sinkage is integrated over the contact
        length by the trapezoid rule (intervals ψ, Δξ N - 1 times, Δξ - ψ), the shear stress by the
        power-law rule of :class:`_PowerLawQuadrature`: both in the compiled kernel
        (``quadrature_kernel.c``, turntrac_cell_outputs), the fields by the numpy code here.
        """
        ws = self._workspace()
        z_min = sigma / soil.E1_tilde
        np.add(ws.zk, z_min, ws.z)  # z = σ/Ẽ1 + z_k (its trailing-end column is not read)
        printed = reading.sinkage == "time_integral"
        crawler = reading.resistance_speed == "crawler"
        cap = math.inf
        if crawler:
            shear_stress(ws.shear, ws.age, ws.z, soil, out=ws.eq2)  # Eq (2) (the kernel extrapolates its last column)
            ws.distances()
            if reading.shear_cap:
                cap = soil.c + sigma * math.tan(soil.phi)
        # the trapezoid rule, the extrapolations and the power-law rule in the compiled kernel
        args = ws.kernel
        args.z_min, args.cap, args.with_q, args.with_tau = z_min, cap, printed, crawler
        cell_outputs(ws.kernel_address)
        mean0, mean1, rut0, rut1, q0, q1, r0, r1 = ws.out[:]
        mean = [mean0, mean1]
        Z = [q0, q1] if printed else mean
        R = None  # the as-printed resistance depends on the vehicle speed only (see steady.py)
        if crawler:
            R = [b * r0 if u[0] != 0.0 else 0.0, b * r1 if u[1] != 0.0 else 0.0]
        rut = [rut0, rut1]
        return Z, mean, rut, R

    def _fill_trailing_end(self):
        """Column N+1 of the fields: linear extrapolation from the last two cells to the trailing end,
        Δξ - ψ beyond the last (every field kept >= 0). Under a crawler moving steadily age and shear are
        linear in the distance, so this is exact for them."""
        f, dxi = self.f, self.dxi
        w = [1.0 - psi / dxi for psi in self.psi.tolist()]  # (Δξ - ψ)/Δξ
        for k, rows in enumerate(f[:, :, -3:-1].tolist()):
            for c, ((a, b), wc) in enumerate(zip(rows, w)):
                x = b + (b - a) * wc
                f[k, c, -1] = x if x > 0.0 else 0.0

    # --- changes of the contact length, and FMU state -------------------------------------------
    def remap(self, L):
        """Carry the state over to a new contact length L [m]: the profile, taken at the same relative
        distances d/L behind the leading end, is interpolated onto the new grid (ψ = 0)."""
        L = float(L)
        if L == self.L:
            return
        d = self.distances()
        self._fill_trailing_end()
        rel_old, rel_new = d / self.L, np.arange(self.n) / self.n
        for c in (0, 1):
            for k in range(4):
                self.f[k, c, 1:-1] = np.interp(rel_new, rel_old[c], self.f[k, c])
        self.psi[:] = 0.0
        self.L = L

    def to_dict(self):
        return {"n": self.n, "L": self.L, "f": self.f.tolist(), "psi": self.psi.tolist(),
                "lead": self.lead.tolist()}

    def copy(self):
        """An independent copy of the state (the arrays copied)."""
        other = SoilCells.__new__(SoilCells)
        other.n, other.L = self.n, self.L
        other.f, other.psi, other.lead = self.f.copy(), self.psi.copy(), self.lead.copy()
        other._ws = other._saved = None
        return other

    def checkpoint(self):
        """Save the state (into arrays kept for it) for :meth:`rollback`: what a step that may be refused
        needs, cheaper than :meth:`copy` (no new arrays, and the workspace stays valid)."""
        saved = self._saved
        if saved is None or saved[0].shape != self.f.shape:
            saved = self._saved = [np.empty_like(self.f), None]
        saved[0][...] = self.f
        saved[1] = (*self.psi.tolist(), *self.lead.tolist(), self.L)  # (floats: cheaper than two arrays)

    def rollback(self):
        """Back to the state of the last :meth:`checkpoint` (in place)."""
        f, (psi0, psi1, lead0, lead1, L) = self._saved
        self.f[...] = f
        self.psi[0], self.psi[1] = psi0, psi1
        self.lead[0], self.lead[1] = lead0, lead1
        self.L = L

    @classmethod
    def from_dict(cls, d):
        self = cls(d["n"], d["L"])
        self.f = np.array(d["f"], dtype=float).reshape(4, 2, self.n + 2)
        self.psi = np.array(d["psi"], dtype=float)
        self.lead = np.array(d["lead"], dtype=float)
        return self
