"""The one-line error of a scenario file, and how a message shows a value."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError


class ScenarioError(InputError):
    """A problem with a scenario file, printed as ``FILE: FIELD: message``."""

    def __init__(self, file: str | Path, field: str, message: str):
        self.file, self.field, self.message = str(file), field, message
        super().__init__(f"{self.file}: {field}: {message}" if field else f"{self.file}: {message}")



def _shown(value, limit: int = 80, quote: bool = True) -> str:
    """A value as a message shows it: its repr (or the text itself, unless it holds a newline or
    another unprintable character, which would break the one-line message), cut to ``limit`` characters."""
    text = repr(value) if quote or not str(value).isprintable() else str(value)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"

