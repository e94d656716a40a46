"""The coupled vehicle–track time integration: static start, Newmark-beta, moving contact.

The unknowns are the vehicles' DOFs ``y`` (dense, small) and the track's DOFs ``u``
(banded), coupled only through the wheel–rail contact forces ``lambda_s`` (one per wheel,
N, compression positive).  Each step solves the implicit Newmark equations exactly by a
Schur complement on the contact forces:

* track:   ``A_t u = b_t + sum_s lambda_s N_s``
* vehicle: ``A_v y = b_v - E lambda``           ->  ``y = y* - H lambda``
* contact: ``lambda_s = F(delta_s)``, ``delta_s = Z_ws - N_s . u - r~_s``

with ``A_t = K_t + a0 M_t + a1 C_t`` factorised once (banded Cholesky, kept as a unit-
diagonal factor by rows) and ``A_v^-1`` formed once.  Columns ``c_j = A_t^-1 e_j`` for the
rail DOFs under each wheel are cached (new ones only when a wheel enters a new element);
they give the track's compliance under the wheels, ``N_s . A_t^-1 N_r``, and its free
response there, ``N_s . u* = sum_j N_sj c_j . b_t`` (``u* = A_t^-1 b_t`` is never formed).
Once the contact forces are known, one banded solve of ``b_t + sum_s lambda_s N_s`` gives
``u``, so a step costs one banded solve, one band product of ``M_t`` and ``C_t`` and a
few dot products.  The contact law is linear (``F = K_H delta``, a linear solve of the
``n_w x n_w`` system) or Hertz (``F = (delta/G)^1.5``, Newton on the contact forces).

Displacements are stepped from the static equilibrium ``U0`` (``D = U - U0``,
``docs/model.md`` s.6); the static state follows from the vehicle's statics: the wheel
loads are those of the statically determinate vehicle, the track deflects under them and
its own weight, and the vehicle settles on the deflected rail plus irregularity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
import scipy.linalg

from .contact import linear_stiffness, static_compression
from .scenario import Scenario
from .track import TrackSystem, build_track
from .vehicle import VehicleModel, build_vehicle, static_wheel_loads

__all__ = ["Train", "build_train", "RawRun", "run", "RunawayError", "static_state", "irregularity_on_steps"]


class RunawayError(RuntimeError):
    """The integration blew up (non-finite or runaway displacement)."""


@dataclass(frozen=True)
class Train:
    """All vehicles of a scenario as one block-diagonal system (half system).

    Attributes
    ----------
    vehicles : tuple of VehicleModel
    M, C, K : ndarray
        Block-diagonal vehicle matrices.
    gravity : ndarray
        Gravity load per unit g (kg).
    offsets : ndarray
        First DOF of each vehicle.
    wheel_dof : ndarray
        Global DOF of each wheelset, numbered from the front of the train.
    lags : ndarray
        Each wheelset's distance behind the leading wheelset, m.
    """

    vehicles: tuple[VehicleModel, ...]
    M: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    K: np.ndarray = field(repr=False)
    gravity: np.ndarray = field(repr=False)
    offsets: np.ndarray
    wheel_dof: np.ndarray
    lags: np.ndarray

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]


def build_train(scenario: Scenario) -> Train:
    """Assemble the vehicles of ``scenario`` into one block-diagonal system."""
    models = tuple(build_vehicle(v) for v in scenario.vehicles)
    n = sum(m.n_dof for m in models)
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    grav = np.zeros(n)
    offsets, wheel_dof = [], []
    k = 0
    for m in models:
        sl = slice(k, k + m.n_dof)
        M[sl, sl], C[sl, sl], K[sl, sl] = m.M, m.C, m.K
        grav[sl] = m.gravity
        offsets.append(k)
        wheel_dof.extend(k + d for d in m.wheelset_dof)
        k += m.n_dof
    return Train(models, M, C, K, grav, np.array(offsets), np.array(wheel_dof), np.array(scenario.wheelset_lags))


# --------------------------------------------------------------------------- numba kernels


@numba.njit(cache=True)
def _full_rows(ab):
    """A symmetric matrix in lower band form ``ab[d, j] = A[j + d, j]`` by rows:
    ``R[i, bw + d] = A[i, i + d]`` for ``-bw <= d <= bw`` (zero outside the matrix)."""
    bw = ab.shape[0] - 1
    n = ab.shape[1]
    R = np.zeros((n, 2 * bw + 1))
    for d in range(bw + 1):
        for j in range(n - d):
            R[j, bw + d] = ab[d, j]
            R[j + d, bw - d] = ab[d, j]
    return R


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _band_matvec2(RA, x, RB, y, out):
    """out += A x + B y, A and B by rows (:func:`_full_rows`, one bandwidth)."""
    bw = (RA.shape[1] - 1) // 2
    n = x.shape[0]
    for i in range(n):
        acc = 0.0
        if bw <= i < n - bw:
            for k in range(2 * bw + 1):
                acc += RA[i, k] * x[i + k - bw] + RB[i, k] * y[i + k - bw]
        else:
            for k in range(max(0, bw - i), min(2 * bw + 1, n - i + bw)):
                acc += RA[i, k] * x[i + k - bw] + RB[i, k] * y[i + k - bw]
        out[i] += acc


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _dot(a, b):
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@numba.njit(cache=True)
def _unit_factor(cb):
    """The band Cholesky factor ``cb[d, j] = L[j + d, j]`` as ``L = U S``, U unit lower:
    ``fwd[i, d] = U[i, i - d]``, ``bwd[i, d] = U[i + d, i]`` (d = 1..bw) and ``s2inv = 1/S^2``."""
    bw = cb.shape[0] - 1
    n = cb.shape[1]
    fwd = np.zeros((n, bw + 1))
    bwd = np.zeros((n, bw + 1))
    s2inv = np.empty(n)
    for j in range(n):
        s2inv[j] = 1.0 / (cb[0, j] * cb[0, j])
        for d in range(1, bw + 1):
            if j + d < n:
                u = cb[d, j] / cb[0, j]
                bwd[j, d] = u
                fwd[j + d, d] = u
    return fwd, bwd, s2inv


@numba.njit(cache=True)
def _chol_solve(fwd, bwd, s2inv, b, first):
    """Solve ``U S^2 U^T x = b`` in place (:func:`_unit_factor`); ``b[:first]`` must be zero.

    With a unit diagonal neither substitution divides; the forward one starts at ``first``."""
    bw = fwd.shape[1] - 1
    n = b.shape[0]
    for i in range(first, n):
        s = b[i]
        for d in range(min(bw, i - first), 0, -1):
            s -= fwd[i, d] * b[i - d]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i] * s2inv[i]
        for d in range(min(bw, n - 1 - i), 0, -1):
            s -= bwd[i, d] * b[i + d]
        b[i] = s


@numba.njit(cache=True)
def _locate(x, h, n_el):
    e = int(np.floor(x / h))
    if e < 0:
        e = 0
    if e > n_el - 1:
        e = n_el - 1
    t = (x - e * h) / h
    N = np.empty(4)
    N[0] = 1.0 - 3.0 * t * t + 2.0 * t * t * t
    N[1] = h * (t - 2.0 * t * t + t * t * t)
    N[2] = 3.0 * t * t - 2.0 * t * t * t
    N[3] = h * (-t * t + t * t * t)
    return e, N


@numba.njit(cache=True)
def _column(fwd, bwd, s2inv, dof):
    """Column ``dof`` of the inverse of the factorised matrix."""
    z = np.zeros(fwd.shape[0])
    z[dof] = 1.0
    _chol_solve(fwd, bwd, s2inv, z, dof)
    return z


@numba.njit(cache=True)
def _loop(
    n_first, n_last, dt, beta, gamma, x_start, speed, lags, rtilde,
    # track: M and C by rows (_full_rows), the factor of A_t (_unit_factor)
    t_RM, t_RC, fwd, bwd, s2inv, t_f0, el_dofs, h, n_el,
    # vehicle
    v_M, v_C, v_Ainv, v_f0, wheel_dof,
    # contact: mode 0 linear (kh), 1 Hertz (G), 2 prescribed forces (lam as given)
    contact_mode, kh, G, delta0,
    # outputs
    every, P_out, y0_out, rail_dofs, rail_N, u0_rail, centre_rows, n_settle, max_disp,
    # state, changed in place: displacement/velocity/acceleration of track and vehicle,
    # contact forces, cached columns, their elements
    Dt, Vt, At, Dv, Vv, Av, lam, cols, cur_el,
    # recorders, changed in place
    out_d, out_a, out_lam, out_rail, st_D, st_V, summary, max_rail, counts,
):
    """Steps n_first..n_last-1 -> n_first+1..n_last; returns the failing step or -1."""
    nt = t_f0.shape[0]
    nv = v_M.shape[0]
    nw = lags.shape[0]
    a0 = 1.0 / (beta * dt * dt)
    a1 = gamma / (beta * dt)
    a2 = 1.0 / (beta * dt)
    a3 = 1.0 / (2.0 * beta) - 1.0
    a4 = gamma / beta - 1.0
    a5 = dt / 2.0 * (gamma / beta - 2.0)

    # H = A_v^-1 E and E^T A_v^-1 E
    H = np.zeros((nv, nw))
    for s in range(nw):
        for i in range(nv):
            H[i, s] = v_Ainv[i, wheel_dof[s]]

    Ns = np.zeros((nw, 4))
    n_rp = rail_dofs.shape[0]
    n_c = centre_rows.shape[0]
    n_out = P_out.shape[0]
    keep_state = st_D.shape[0] > 0
    fail_step = -1
    bt = np.zeros(nt)
    bv = np.zeros(nv)
    pv = np.zeros(nv)
    qv = np.zeros(nv)
    p_ = np.zeros(nt)
    q_ = np.zeros(nt)
    W = np.zeros((nw, nw))
    dstar = np.zeros(nw)
    ys = np.zeros(nv)

    for n in range(n_first + 1, n_last + 1):
        xl = x_start + speed * dt * n
        # --- track load b = M p + C q - f0; the free response u* = A_t^-1 b is needed only
        # under the wheels, where it is (column of A_t^-1) . b
        if nt > 0:
            for i in range(nt):
                p_[i] = a0 * Dt[i] + a2 * Vt[i] + a3 * At[i]
                q_[i] = a1 * Dt[i] + a4 * Vt[i] + a5 * At[i]
                bt[i] = -t_f0[i]
            _band_matvec2(t_RM, p_, t_RC, q_, bt)
            for s in range(nw):
                e, N = _locate(xl - lags[s], h, n_el)
                for j in range(4):
                    Ns[s, j] = N[j]
                if e != cur_el[s]:
                    if cur_el[s] >= 0 and e == cur_el[s] + 1:
                        for i in range(nt):
                            cols[s, 0, i] = cols[s, 2, i]
                            cols[s, 1, i] = cols[s, 3, i]
                        cols[s, 2] = _column(fwd, bwd, s2inv, el_dofs[e, 2])
                        cols[s, 3] = _column(fwd, bwd, s2inv, el_dofs[e, 3])
                    else:
                        for j in range(4):
                            cols[s, j] = _column(fwd, bwd, s2inv, el_dofs[e, j])
                    cur_el[s] = e
        # --- vehicle predictor y* = A_v^-1 (M p + C q + f0)
        for j in range(nv):
            pv[j] = a0 * Dv[j] + a2 * Vv[j] + a3 * Av[j]
            qv[j] = a1 * Dv[j] + a4 * Vv[j] + a5 * Av[j]
        for i in range(nv):
            acc = v_f0[i]
            for j in range(nv):
                acc += v_M[i, j] * pv[j] + v_C[i, j] * qv[j]
            bv[i] = acc
        for i in range(nv):
            acc = 0.0
            for j in range(nv):
                acc += v_Ainv[i, j] * bv[j]
            ys[i] = acc
        # --- contact compliance W and free compression delta*
        for s in range(nw):
            d = ys[wheel_dof[s]] - rtilde[n, s]
            if nt > 0:
                for j in range(4):
                    d -= Ns[s, j] * _dot(cols[s, j], bt)
            dstar[s] = d
            for r in range(nw):
                # the track's part: N_s^T A_t^-1 N_r, from the cached columns under wheel r
                w = H[wheel_dof[s], r]
                if nt > 0:
                    e = cur_el[s]
                    for j in range(4):
                        dof = el_dofs[e, j]
                        gj = 0.0
                        for k in range(4):
                            gj += Ns[r, k] * cols[r, k, dof]
                        w += Ns[s, j] * gj
                W[s, r] = w
        # --- contact forces
        if contact_mode == 2:
            pass  # prescribed (moving) forces: lam stays as given
        elif contact_mode == 0:
            Smat = W.copy()
            for s in range(nw):
                Smat[s, s] += 1.0 / kh[s]
            lam[:] = np.linalg.solve(Smat, dstar + delta0)
        else:
            for it in range(50):
                delta = dstar + delta0 - W @ lam
                R = np.empty(nw)
                J = np.eye(nw)
                for s in range(nw):
                    if delta[s] > 0.0:
                        f = (delta[s] / G) ** 1.5
                        kt = 1.5 * np.sqrt(delta[s]) / G ** 1.5
                    else:
                        f = 0.0
                        kt = 0.0
                    R[s] = lam[s] - f
                    for r in range(nw):
                        J[s, r] += kt * W[s, r]
                step = np.linalg.solve(J, R)
                for s in range(nw):
                    lam[s] -= step[s]
                # a contact force is never tensile in the Hertz law
                for s in range(nw):
                    if lam[s] < 0.0:
                        lam[s] = 0.0
                if np.max(np.abs(step)) <= 1e-10 * (1.0 + np.max(np.abs(lam))):
                    break
        # --- new displacements: the track's by one solve of b + sum_s lam_s N_s
        if nt > 0:
            for s in range(nw):
                e = cur_el[s]
                for j in range(4):
                    bt[el_dofs[e, j]] += lam[s] * Ns[s, j]
            _chol_solve(fwd, bwd, s2inv, bt, 0)
        for i in range(nv):
            acc = ys[i]
            for s in range(nw):
                acc -= H[i, s] * lam[s]
            ys[i] = acc
        # --- Newmark update
        for i in range(nt):
            a_new = a0 * (bt[i] - Dt[i]) - a2 * Vt[i] - a3 * At[i]
            Vt[i] += dt * ((1.0 - gamma) * At[i] + gamma * a_new)
            At[i] = a_new
            Dt[i] = bt[i]
        for i in range(nv):
            a_new = a0 * (ys[i] - Dv[i]) - a2 * Vv[i] - a3 * Av[i]
            Vv[i] += dt * ((1.0 - gamma) * Av[i] + gamma * a_new)
            Av[i] = a_new
            Dv[i] = ys[i]
        # --- checks and summaries
        big = 0.0
        for i in range(nv):
            big = max(big, abs(Dv[i]))
        for i in range(nt):
            big = max(big, abs(Dt[i]))
        if not np.isfinite(big) or big > max_disp:
            fail_step = n
            break
        for s in range(nw):
            if contact_mode == 1:
                if lam[s] <= 0.0:
                    counts[1] += 1
                    break
            elif contact_mode == 0 and lam[s] < 0.0:
                counts[0] += 1
                break
        if n >= n_settle:
            for s in range(nw):
                summary[1] = max(summary[1], lam[s])
                summary[2] = min(summary[2], lam[s])
            for c in range(n_c):
                acc = 0.0
                row = centre_rows[c]
                for j in range(nv):
                    acc += P_out[row, j] * Av[j]
                summary[0] = max(summary[0], abs(acc))
            for p in range(n_rp):
                ur = u0_rail[p]
                if nt > 0:
                    for j in range(4):
                        ur += rail_N[p, j] * Dt[rail_dofs[p, j]]
                max_rail[p] = max(max_rail[p], ur)
        if n % every == 0:
            k = n // every
            for r in range(n_out):
                dsum = y0_out[r]
                asum = 0.0
                for j in range(nv):
                    dsum += P_out[r, j] * Dv[j]
                    asum += P_out[r, j] * Av[j]
                out_d[k, r] = dsum
                out_a[k, r] = asum
            for s in range(nw):
                out_lam[k, s] = lam[s]
            for p in range(n_rp):
                ur = u0_rail[p]
                if nt > 0:
                    for j in range(4):
                        ur += rail_N[p, j] * Dt[rail_dofs[p, j]]
                out_rail[k, p] = ur
            if keep_state:
                for i in range(nt):
                    st_D[k, i] = Dt[i]
                    st_V[k, i] = Vt[i]
                for i in range(nv):
                    st_D[k, nt + i] = Dv[i]
                    st_V[k, nt + i] = Vv[i]
    return fail_step


# --------------------------------------------------------------------------- driver


@dataclass(frozen=True)
class RawRun:
    """Everything a run produced, as arrays (``results.py`` turns it into a Dataset).

    Shapes use ``n_keep`` kept steps, ``n_v`` vehicles, ``n_p`` car body points,
    ``n_w`` wheelsets, ``n_r`` rail points and ``n_m`` the largest number of modes.
    Displacements are total (from the unloaded geometry, m), accelerations dynamic.
    """

    time: np.ndarray
    carbody_displacement: np.ndarray
    carbody_acceleration: np.ndarray
    bogie_displacement: np.ndarray
    bogie_pitch: np.ndarray
    wheelset_displacement: np.ndarray
    contact_force: np.ndarray
    irregularity: np.ndarray
    rail_displacement: np.ndarray
    modal_coordinate: np.ndarray
    contact_stiffness: np.ndarray
    static_wheel_load: np.ndarray
    carbody_frequencies: np.ndarray
    max_abs_carbody_centre_acceleration: float
    max_contact_force: float
    min_contact_force: float
    max_rail_displacement: np.ndarray
    tension_steps: int
    loss_of_contact_steps: int
    n_steps: int
    n_dof: int
    state_displacement: np.ndarray | None = None
    state_velocity: np.ndarray | None = None
    static_state: np.ndarray | None = None


def _output_rows(train: Train, points) -> tuple[np.ndarray, dict]:
    """Rows of P (outputs = P y): car body points, centres, bogie Z/theta, wheelsets, modes."""
    rows, index = [], {}
    n = train.n_dof
    n_m = max(v.carbody.n_modes for v in train.vehicles)

    def unit(i):
        r = np.zeros(n)
        r[i] = 1.0
        return r

    def block(name, vec_list):
        index[name] = (len(rows), len(rows) + len(vec_list))
        rows.extend(vec_list)

    for iv, (v, off) in enumerate(zip(train.vehicles, train.offsets)):
        pad = lambda r: np.concatenate([np.zeros(off), r, np.zeros(n - off - v.n_dof)])  # noqa: E731
        block(("carbody", iv), [pad(v.carbody_shape(x)) for x in points])
        block(("centre", iv), [pad(v.carbody_shape(v.carbody.length / 2))])
        block(("bogie", iv), [unit(off + v.bogie_dof[0]), unit(off + v.bogie_dof[2])])
        block(("pitch", iv), [unit(off + v.bogie_dof[1]), unit(off + v.bogie_dof[3])])
        block(("modes", iv), [unit(off + 2 + k) if k < v.carbody.n_modes else np.zeros(n) for k in range(n_m)])
    block("wheels", [unit(d) for d in train.wheel_dof])
    return np.array(rows), index


def static_state(scenario: Scenario, train: Train, system: TrackSystem, r0: np.ndarray, loads=None):
    """Static equilibrium at the start position: (U0 vehicle, U0 track, wheel loads, compressions).

    ``loads`` (N per wheelset) replaces the vehicles' static wheel loads on the track.
    """
    g = scenario.run.gravity
    if loads is None:
        P0 = np.concatenate([static_wheel_loads(v.params, g) for v in train.vehicles])
    else:
        P0 = np.asarray(loads, dtype=float)
    G = scenario.contact.hertz_constant
    if scenario.contact.model == "linear":
        delta0 = np.maximum(P0, 0.0) / linear_stiffness(np.maximum(P0, 1.0), G)
    else:
        delta0 = static_compression(np.maximum(P0, 0.0), G)
    x_wheels = scenario.run.start - train.lags
    ut = np.zeros(system.n_dof)
    u_under = np.zeros(len(P0))
    if system.n_dof:
        F = system.gravity_load(g)
        for x, p in zip(x_wheels, P0):
            F = F + system.point_load(x, p)
        ut = scipy.linalg.solveh_banded(system.banded(system.K), F, lower=True)
        u_under = np.array([system.rail_displacement(ut, x) for x in x_wheels])
    zw = u_under + r0 + delta0
    w = train.wheel_dof
    f = np.setdiff1d(np.arange(train.n_dof), w)
    yv = np.zeros(train.n_dof)
    yv[w] = zw
    Fv = g * train.gravity
    yv[f] = np.linalg.solve(train.K[np.ix_(f, f)], Fv[f] - train.K[np.ix_(f, w)] @ zw)
    return yv, ut, P0, delta0


def run(scenario: Scenario, irregularity_under_wheels: np.ndarray | None = None, keep_state: bool = False,
        max_displacement: float = 1.0, progress=None, moving_forces=None) -> RawRun:
    """Integrate ``scenario`` from its static start to its end.

    Parameters
    ----------
    scenario : Scenario
    irregularity_under_wheels : ndarray, optional
        ``r`` under each wheelset at every step, shape ``(n_steps + 1, n_w)`` (m); by
        default evaluated from the scenario's irregularities.
    keep_state : bool
        Also keep every kept step's full displacement and velocity (tests, energy).
    max_displacement : float
        A dynamic displacement above this (m) stops the run with :class:`RunawayError`.
    progress : callable, optional
        Called as ``progress(steps_done, n_steps)`` about a hundred times during the run.
    moving_forces : array_like, optional
        Constant vertical forces (N, one per wheelset, zeros allowed) that move with the
        wheelsets over the track instead of the vehicles: the track alone under moving loads
        (the vehicles stay in their static state and their outputs mean nothing).
    """
    r = scenario.run
    train = build_train(scenario)
    system = build_track(scenario.track)
    n_steps = r.n_steps
    dt, v = r.time_step, r.speed_ms
    lags = train.lags
    nw = len(lags)
    if irregularity_under_wheels is None:
        irregularity_under_wheels = irregularity_on_steps(scenario, n_steps)
    rr = np.ascontiguousarray(irregularity_under_wheels, dtype=float)
    beta, gamma = r.newmark_beta, r.newmark_gamma
    a0, a1 = 1.0 / (beta * dt * dt), gamma / (beta * dt)

    yv0, ut0, P0, delta0 = static_state(scenario, train, system, rr[0], loads=moving_forces)
    G = scenario.contact.hertz_constant
    kh = linear_stiffness(np.maximum(P0, 1.0), G)
    contact_mode = 1 if scenario.contact.model == "hertz" else 0
    if moving_forces is not None:
        contact_mode = 2
    # the static rail under each wheel at each step, N(x_s(t)).u0, enters rtilde below
    x_steps = r.start + v * dt * np.arange(n_steps + 1)
    rtilde = rr.copy()
    if system.n_dof:
        h = system.element_length
        n_el = system.n_elements
        el_dofs = np.ascontiguousarray(system._element_dofs(), dtype=np.int64)
        for s in range(nw):
            rtilde[:, s] += system.rail_displacement(ut0, x_steps - lags[s])
        A_t = system.K + a0 * system.M + a1 * system.C
        t_chol = scipy.linalg.cholesky_banded(system.banded(A_t), lower=True)
        t_M, t_C = system.banded(system.M), system.banded(system.C)
        f0 = np.zeros(system.n_dof)
        for x, p in zip(r.start - lags, P0):
            f0 += system.point_load(x, p)
    else:
        h, n_el = 1.0, 1
        el_dofs = np.zeros((1, 4), dtype=np.int64)
        t_chol = t_M = t_C = np.zeros((1, 0))
        f0 = np.zeros(0)
    # delta = Z_w - N.u - r = delta0 + D_w - N.D_u - rtilde with rtilde = r + N.u0 - Z_w0 + delta0
    rtilde -= yv0[train.wheel_dof] - delta0
    A_v = train.K + a0 * train.M + a1 * train.C
    v_Ainv = np.linalg.inv(A_v)
    v_f0 = np.zeros(train.n_dof)
    v_f0[train.wheel_dof] = P0  # the static contact forces, removed with -E lambda

    points = scenario.carbody_points
    P_out, index = _output_rows(train, points)
    y0_out = P_out @ yv0
    centre_rows = np.array([index[("centre", i)][0] for i in range(len(train.vehicles))])
    rail_pts = np.array(scenario.rail_points)
    if system.n_dof:
        rd, rN = system.shape_functions(rail_pts)
        rail_dofs = np.ascontiguousarray(rd, dtype=np.int64)
        rail_N = np.ascontiguousarray(rN)
        u0_rail = np.array([system.rail_displacement(ut0, x) for x in rail_pts])
    else:
        rail_dofs = np.zeros((len(rail_pts), 4), dtype=np.int64)
        rail_N = np.zeros((len(rail_pts), 4))
        u0_rail = np.zeros(len(rail_pts))
    n_settle = int(np.ceil(scenario.output.settle / (v * dt) - 1e-9))
    every = scenario.output.every

    nt, nv = system.n_dof, train.n_dof
    n_keep = n_steps // every + 1
    n_out = P_out.shape[0]
    state = [np.zeros(nt), np.zeros(nt), np.zeros(nt), np.zeros(nv), np.zeros(nv), np.zeros(nv),
             P0.copy(), np.zeros((nw, 4, nt)), -np.ones(nw, dtype=np.int64)]
    out_d = np.zeros((n_keep, n_out))
    out_d[0] = y0_out
    out_a = np.zeros((n_keep, n_out))
    out_lam = np.zeros((n_keep, nw))
    out_lam[0] = P0
    out_rail = np.zeros((n_keep, len(rail_pts)))
    out_rail[0] = u0_rail
    n_state = n_keep if keep_state else 0
    st_D = np.zeros((n_state, nt + nv))
    st_V = np.zeros((n_state, nt + nv))
    # summaries: max |centre acceleration|, max and min contact force; step 0 counts if settle is 0
    if n_settle <= 0:
        summary = np.array([0.0, P0.max(), P0.min()])
        max_rail = u0_rail.copy()
    else:
        summary = np.array([0.0, -np.inf, np.inf])
        max_rail = np.full(len(rail_pts), -np.inf)
    counts = np.zeros(2, dtype=np.int64)
    track_args = (_full_rows(t_M), _full_rows(t_C), *_unit_factor(t_chol))
    args_before = (dt, beta, gamma, r.start, v, lags, rtilde, *track_args, f0, el_dofs, h, n_el,
                   train.M, train.C, v_Ainv, v_f0, train.wheel_dof.astype(np.int64), contact_mode, kh, G, delta0,
                   every, P_out, y0_out, rail_dofs, rail_N, u0_rail, centre_rows, n_settle, max_displacement,
                   *state, out_d, out_a, out_lam, out_rail, st_D, st_V, summary, max_rail, counts)
    chunk = max(every, (max(1, n_steps // 100) // every) * every) if progress else n_steps
    done = 0
    fail_step = -1
    while done < n_steps and fail_step < 0:
        last = min(n_steps, done + chunk)
        fail_step = _loop(done, last, *args_before)
        done = last
        if progress:
            progress(done, n_steps)
    if fail_step >= 0:
        raise RunawayError(
            f"the run blew up at step {fail_step} (t = {fail_step * dt:.6g} s, leading wheelset at "
            f"{r.start + v * dt * fail_step:.6g} m): a displacement left +-{max_displacement:g} m or became "
            "non-finite; reduce run.time_step or check the scenario's stiffness and mass values"
        )
    max_acc, max_lam, min_lam = summary
    n_tension, n_loss = counts
    nveh = len(train.vehicles)
    n_m = max(vm.carbody.n_modes for vm in train.vehicles)

    def take(name, arr):
        a, b = index[name]
        return arr[:, a:b]

    cd = np.stack([take(("carbody", i), out_d) for i in range(nveh)], axis=1)
    ca = np.stack([take(("carbody", i), out_a) for i in range(nveh)], axis=1)
    bd = np.stack([take(("bogie", i), out_d) for i in range(nveh)], axis=1)
    bp = np.stack([take(("pitch", i), out_d) for i in range(nveh)], axis=1)
    md = np.stack([take(("modes", i), out_d) for i in range(nveh)], axis=1)
    for i, vm in enumerate(train.vehicles):
        md[:, i, vm.carbody.n_modes:] = np.nan
    freqs = np.full((nveh, n_m), np.nan)
    for i, vm in enumerate(train.vehicles):
        freqs[i, : vm.carbody.n_modes] = vm.carbody.frequencies_hz
    kept = np.arange(n_keep) * every
    return RawRun(
        time=kept * dt,
        carbody_displacement=cd,
        carbody_acceleration=ca,
        bogie_displacement=bd,
        bogie_pitch=bp,
        wheelset_displacement=take("wheels", out_d),
        contact_force=out_lam,
        irregularity=rr[kept],
        rail_displacement=out_rail,
        modal_coordinate=md,
        contact_stiffness=kh,
        static_wheel_load=P0,
        carbody_frequencies=freqs,
        max_abs_carbody_centre_acceleration=float(max_acc),
        max_contact_force=float(max_lam),
        min_contact_force=float(min_lam),
        max_rail_displacement=np.asarray(max_rail),
        tension_steps=int(n_tension),
        loss_of_contact_steps=int(n_loss),
        n_steps=n_steps,
        n_dof=train.n_dof + system.n_dof,
        state_displacement=st_D if keep_state else None,
        state_velocity=st_V if keep_state else None,
        static_state=np.concatenate([ut0, yv0]) if keep_state else None,
    )


def irregularity_on_steps(scenario: Scenario, n_steps: int) -> np.ndarray:
    """``r`` under every wheelset at every step, shape ``(n_steps + 1, n_w)`` (m)."""
    lags = np.array(scenario.wheelset_lags)
    if not scenario.irregularity:
        return np.zeros((n_steps + 1, len(lags)))
    from .irregularity import build_profile

    profile = build_profile(scenario.irregularity)
    h = scenario.run.speed_ms * scenario.run.time_step
    # one call for all wheels: they share the grid spacing, so the phasor increments too
    return profile.on_grid(scenario.run.start - lags, h, n_steps + 1).T.copy()
