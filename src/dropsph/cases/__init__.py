"""Built-in cases, one TOML file each in this folder."""

from __future__ import annotations

from importlib.resources import files


def names() -> list[str]:
    """Names of the built-in cases."""
    return sorted(p.name.removesuffix(".toml") for p in files(__name__).iterdir() if p.name.endswith(".toml"))


def text(name: str) -> str:
    """TOML text of the built-in case ``name``."""
    if name not in names():
        raise KeyError(name)
    return files(__name__).joinpath(f"{name}.toml").read_text()
