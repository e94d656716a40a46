"""Built-in scenarios and sweeps: one TOML file each, named by its file stem.

Scenarios are the ``*.toml`` files of this folder, sweeps those of ``sweeps/`` (their
``base`` is a scenario of this folder, as ``"../name.toml"``).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["preset_names", "preset_path", "sweep_preset_names", "sweep_preset_path"]

_HERE = Path(__file__).parent
_SWEEPS = _HERE / "sweeps"


def _names(folder: Path) -> list[str]:
    return sorted(p.stem for p in folder.glob("*.toml"))


def _path(folder: Path, name: str, what: str) -> Path:
    path = folder / f"{name}.toml"
    if not path.is_file():
        raise KeyError(f"no {what} {name!r}; known: {', '.join(_names(folder)) or 'none'}")
    return path


def preset_names() -> list[str]:
    """Names of the built-in scenarios."""
    return _names(_HERE)


def preset_path(name: str) -> Path:
    """Path of the built-in scenario ``name`` (``KeyError`` naming the known ones if absent)."""
    return _path(_HERE, name, "preset")


def sweep_preset_names() -> list[str]:
    """Names of the built-in sweeps (the studies of the source papers)."""
    return _names(_SWEEPS)


def sweep_preset_path(name: str) -> Path:
    """Path of the built-in sweep ``name`` (``KeyError`` naming the known ones if absent)."""
    return _path(_SWEEPS, name, "sweep preset")
