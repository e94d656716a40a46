"""Figures (matplotlib, "Agg" backend, imported only when a figure is drawn)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .track import Receptance, Resonances

__all__ = ["plot_receptance"]


def plot_receptance(at_sleeper: "Receptance", at_midspan: "Receptance", resonances: "Resonances | None",
                    path: str | Path, title: str = "") -> Path:
    """Two-panel track receptance figure: log-log magnitude and phase of u/F.

    Parameters
    ----------
    at_sleeper, at_midspan : Receptance
        Point receptances of the rail above a sleeper and at mid-span.
    resonances : Resonances or None
        Marked as vertical lines, listed in the legend: full-track (FT),
        sleeper/ballast (SB) and pinned–pinned (PP) resonances, the mid-span (AM) and
        above-sleeper (AS) anti-resonances.
    path : path
        Output file (PNG, PDF, SVG: by suffix).
    title : str
        Figure title.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(8, 7), gridspec_kw={"height_ratios": [2, 1]})
    curves = [(at_sleeper, "above sleeper", "C0"), (at_midspan, "mid-span", "C3")]
    for r, label, colour in curves:
        ax_m.loglog(r.frequencies, np.abs(r.rail), color=colour, label=f"rail, {label} (x = {r.x_force:g} m)")
        ax_p.semilogx(r.frequencies, np.degrees(np.angle(r.rail)), color=colour)
    ax_m.set_ylabel("receptance |u/F| (m/N)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_p.set_ylim(-185, 5)
    ax_p.set_yticks([-180, -135, -90, -45, 0])
    if resonances is not None:
        marks = [
            ("FT", resonances.full_track, "full-track resonance", "-", "k"),
            ("SB", resonances.sleeper_ballast, "sleeper/ballast resonance", "--", "k"),
            ("PP", resonances.pinned_pinned, "pinned–pinned resonance (mid-span)", "-", "C3"),
            ("AM", resonances.midspan_antiresonance, "mid-span anti-resonance", ":", "C3"),
            ("AS", resonances.sleeper_antiresonance, "anti-resonance above sleeper", ":", "C0"),
        ]
        fmin, fmax = at_sleeper.frequencies[0], at_sleeper.frequencies[-1]
        shown = [m for m in marks if m[1] is not None and fmin <= m[1] <= fmax]
        for tag, f, label, style, colour in shown:
            ax_m.axvline(f, linestyle=style, color=colour, linewidth=0.9, label=f"{tag}: {label}, {f:.0f} Hz")
            ax_p.axvline(f, linestyle=style, color=colour, linewidth=0.9)
        ax_m.text(0.99, 0.97, f"Euler–Bernoulli pinned–pinned formula: {resonances.pinned_pinned_formula:.0f} Hz",
                  transform=ax_m.transAxes, ha="right", va="top", fontsize=8)
    ax_m.legend(loc="lower left", fontsize=8)
    ax_m.grid(True, which="both", alpha=0.3)
    ax_p.grid(True, which="both", alpha=0.3)
    ax_m.set_title(title or "Track receptance (point, per rail)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
