"""Where the shipped models and scenarios are, in a source checkout and in a wheel."""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _data_root() -> Path:
    installed = _PACKAGE / "_data"
    return installed if installed.is_dir() else _PACKAGE.parent


def models_dir() -> Path:
    return _data_root() / "models"


def scenarios_dir() -> Path:
    return _data_root() / "scenarios"


def model_file(relative: str) -> Path:
    path = models_dir() / relative
    if not path.is_file():
        raise FileNotFoundError(f"no model file {relative!r} under {models_dir()}")
    return path
