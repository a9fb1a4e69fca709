"""The installed versions of our dependencies and the ranges fuzzy_sm declares for them (docs/dependencies.md).

The lowest layer: the standard library and ``packaging`` only, so that any module may say which version to
install (a missing package's hint, ``fuzzy-sm doctor``, ``run.json``) from the ranges of ``pyproject.toml``
as installed, never from a copy typed elsewhere.
"""

from __future__ import annotations

from importlib import metadata


def installed(distribution: str) -> str | None:
    """The installed version of ``distribution`` (a PyPI name), or ``None`` when it is not installed."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def declared_range(distribution: str) -> str | None:
    """The version range fuzzy_sm declares for ``distribution`` (``">=4.2,<4.3"``), or ``None``.

    Read from the installed package's metadata (its ``pyproject.toml`` ranges, extras included).
    """
    from packaging.requirements import InvalidRequirement, Requirement  # matplotlib's own dependency

    try:
        requirements = metadata.requires("fuzzy_sm") or []
    except metadata.PackageNotFoundError:  # a source checkout on PYTHONPATH without an install
        return None
    wanted = distribution.lower().replace("_", "-")
    for line in requirements:
        try:
            requirement = Requirement(line)
        except InvalidRequirement:
            continue
        if requirement.name.lower().replace("_", "-") == wanted and requirement.specifier:
            # lower bounds first, as pyproject.toml writes them
            specs = sorted(requirement.specifier, key=lambda spec: (spec.operator.startswith("<"), spec.version))
            return ",".join(str(spec) for spec in specs)
    return None


def install_hint(distribution: str, note: str = "") -> str:
    """``pip install 'NAME>=a,<b'`` with fuzzy_sm's declared range for ``distribution`` (and ``note`` after it)."""
    return f"pip install '{distribution}{declared_range(distribution) or ''}'" + (f" ({note})" if note else "")


__all__ = ["declared_range", "install_hint", "installed"]
