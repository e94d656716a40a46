"""Built-in scenarios: one TOML file each in this folder, named by its file stem."""

from __future__ import annotations

from pathlib import Path

__all__ = ["preset_names", "preset_path"]

_HERE = Path(__file__).parent


def preset_names() -> list[str]:
    """Names of the built-in scenarios."""
    return sorted(p.stem for p in _HERE.glob("*.toml"))


def preset_path(name: str) -> Path:
    """Path of the built-in scenario ``name`` (``KeyError`` naming the known ones if absent)."""
    path = _HERE / f"{name}.toml"
    if not path.is_file():
        raise KeyError(f"no preset {name!r}; known presets: {', '.join(preset_names())}")
    return path
