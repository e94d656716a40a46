"""The flexible car body: a free–free Euler–Bernoulli beam by modal superposition.

``Z(xi, t) = Z_c + theta_c (xi - L/2) + sum_n q_n Y_n(xi)`` with the free–free bending
modes ``Y_n`` normalised to ``integral_0^L Y_n^2 dxi = L`` (``docs/model.md`` s.3.1), so
every modal mass equals the car body mass and the bending modes are orthogonal to bounce
and pitch.  All functions are evaluated in a form that stays accurate for large
``beta_n L`` (no cancellation of cosh and sinh), tested to N = 40 and usable far beyond.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

__all__ = ["free_free_roots", "mode_shape", "CarBody"]


@lru_cache(maxsize=64)
def _roots(n: int) -> tuple[float, ...]:
    # cos(x) cosh(x) = 1  <=>  cos(x) - 1/cosh(x) = 0, which is bounded for any x
    f = lambda x: np.cos(x) - 1.0 / np.cosh(x)  # noqa: E731
    out = []
    for k in range(1, n + 1):
        centre = (2 * k + 1) * np.pi / 2
        out.append(brentq(f, centre - 0.25 * np.pi, centre + 0.25 * np.pi, xtol=1e-15, rtol=1e-15, maxiter=200))
    return tuple(out)


def free_free_roots(n: int) -> np.ndarray:
    """The first ``n`` roots ``beta_k L`` of ``cos(beta L) cosh(beta L) = 1`` (k = 1..n).

    Solved (brentq, to round-off) from the bounded form ``cos x - 1/cosh x = 0``;
    ``(2k + 1) pi / 2`` only brackets the root.
    """
    if n < 0:
        raise ValueError("n must be >= 0")
    return np.array(_roots(n), dtype=float)


def _coefficients(bl: np.ndarray):
    """Bounded pieces of ``s_n``: returns ``s`` and ``(1 - s) e^{bL}/2`` in stable form."""
    em = np.exp(-bl)
    den = 1.0 - em * em - 2.0 * np.sin(bl) * em  # (sinh bL - sin bL) * 2 e^{-bL}
    s = (1.0 + em * em - 2.0 * np.cos(bl) * em) / den
    # (1 - s) = 2 e^{-bL} (cos bL - sin bL - e^{-bL}) / den ; keep the e^{-bL} for the caller
    a = (np.cos(bl) - np.sin(bl) - em) / den
    return s, a


def mode_shape(xi, length: float, n_modes: int, derivative: int = 0) -> np.ndarray:
    """Free–free bending mode shapes ``Y_n(xi)`` (or their derivatives), n = 1..n_modes.

    ``Y_n = cosh b xi + cos b xi - s_n (sinh b xi + sin b xi)``, ``b = beta_n``,
    ``integral_0^L Y_n^2 = L``.

    Parameters
    ----------
    xi : float or array_like
        Car body coordinate in m, ``0 <= xi <= length``.
    length : float
        Car body length L in m.
    n_modes : int
        Number of bending modes N.
    derivative : int
        0 (shape), 1 (slope, 1/m), 2 (curvature, 1/m^2) or 3.

    Returns
    -------
    ndarray
        Shape ``xi.shape + (n_modes,)``.
    """
    xi = np.asarray(xi, dtype=float)
    bl = free_free_roots(n_modes)
    b = bl / length
    s, a = _coefficients(bl)
    bx = xi[..., None] * b
    # e^{b xi} (1 - s)/2 = a e^{b xi - bL} and e^{-b xi} (1 + s)/2 are both bounded
    grow = a * np.exp(bx - bl)
    decay = 0.5 * (1.0 + s) * np.exp(-bx)
    c, sn = np.cos(bx), np.sin(bx)
    if derivative == 0:
        y = grow + decay + c - s * sn
    elif derivative == 1:
        y = grow - decay - sn - s * c
    elif derivative == 2:
        y = grow + decay - c + s * sn
    elif derivative == 3:
        y = grow - decay + sn + s * c
    else:
        raise ValueError("derivative must be 0..3")
    return y * b**derivative


@dataclass(frozen=True)
class CarBody:
    """The car body of one vehicle in the half system (``docs/model.md`` s.2, s.3.1).

    Parameters
    ----------
    mass : float
        Half the car body mass, kg.
    pitch_inertia : float
        Half the pitch inertia about the mass centre (at L/2), kg m^2.
    length : float
        L, m.
    bending_stiffness : float
        Half the whole body's EI, N m^2 (0 or ignored for a rigid body).
    damping_ratios : tuple of float
        zeta_n of each bending mode; its length is the number of modes N.
    """

    mass: float
    pitch_inertia: float
    length: float
    bending_stiffness: float
    damping_ratios: tuple[float, ...]

    @property
    def n_modes(self) -> int:
        """N, the number of bending modes (0: rigid body)."""
        return len(self.damping_ratios)

    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates: bounce, pitch and N modal coordinates."""
        return 2 + self.n_modes

    @property
    def roots(self) -> np.ndarray:
        """beta_n L, n = 1..N."""
        return free_free_roots(self.n_modes)

    @property
    def omega(self) -> np.ndarray:
        """Free–free bending circular frequencies omega_n in rad/s."""
        if self.n_modes == 0:
            return np.zeros(0)
        rho_a = self.mass / self.length
        return self.roots**2 / self.length**2 * np.sqrt(self.bending_stiffness / rho_a)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Free–free bending frequencies of the bare beam, Hz."""
        return self.omega / (2 * np.pi)

    def shape(self, xi) -> np.ndarray:
        """Shape vector ``phi(xi) = [1, xi - L/2, Y_1(xi), ..., Y_N(xi)]`` (shape ``xi.shape + (2+N,)``)."""
        xi = np.asarray(xi, dtype=float)
        rigid = np.stack([np.ones_like(xi), xi - self.length / 2], axis=-1)
        if self.n_modes == 0:
            return rigid
        return np.concatenate([rigid, mode_shape(xi, self.length, self.n_modes)], axis=-1)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Generalised mass, damping and stiffness (diagonal), in kg, N s/m, N/m (and per rad)."""
        m = np.r_[self.mass, self.pitch_inertia, np.full(self.n_modes, self.mass)]
        w = self.omega
        c = np.r_[0.0, 0.0, 2.0 * np.asarray(self.damping_ratios) * w * self.mass]
        k = np.r_[0.0, 0.0, self.mass * w**2]
        return np.diag(m), np.diag(c), np.diag(k)

    def gravity_load(self, g: float) -> np.ndarray:
        """Generalised weight ``[m_c g, 0, ..., 0]`` (N): bending modes are orthogonal to a uniform load."""
        f = np.zeros(self.n_dof)
        f[0] = self.mass * g
        return f
