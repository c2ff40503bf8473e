"""The installed millvib version, read once from the package metadata (its one source)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version


def _installed_version() -> str:
    try:
        return version("millvib")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "0+unknown"


__version__ = _installed_version()
