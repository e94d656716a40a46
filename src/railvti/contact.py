"""Wheel–rail contact laws (``docs/model.md`` s.5), per wheel.

Compression ``delta = Z_w - u(x) - r(x)`` (m, positive when the wheel presses on the
rail); forces in N, positive in compression.
"""

from __future__ import annotations

import numpy as np

__all__ = ["linear_stiffness", "hertz_force", "hertz_stiffness", "static_compression"]


def linear_stiffness(static_load, constant: float):
    """Linearised Hertz stiffness ``K_H = 3 P0^(1/3) / (2 G)`` in N/m.

    The tangent of the Hertz law at the static wheel load P0 (N); G in m/N^(2/3).
    """
    return 1.5 * np.cbrt(np.asarray(static_load, dtype=float)) / constant


def static_compression(static_load, constant: float):
    """Hertz compression ``G P0^(2/3)`` (m) under the static wheel load P0 (N)."""
    return constant * np.cbrt(np.asarray(static_load, dtype=float)) ** 2


def hertz_force(delta, constant: float):
    """Non-linear Hertz force ``(delta / G)^(3/2)`` for delta > 0, 0 otherwise (loss of contact), N."""
    d = np.maximum(np.asarray(delta, dtype=float), 0.0)
    return (d / constant) ** 1.5


def hertz_stiffness(delta, constant: float):
    """Tangent ``dF/ddelta = 1.5 sqrt(delta) / G^(3/2)`` of the Hertz law, N/m (0 out of contact)."""
    d = np.maximum(np.asarray(delta, dtype=float), 0.0)
    return 1.5 * np.sqrt(d) / constant**1.5
