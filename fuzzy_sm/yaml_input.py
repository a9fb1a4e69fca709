"""Reading the YAML a user gives (scenarios, sweeps, ladders, tuning spaces): bounded in size, nodes and depth.

A scenario is a few kilobytes; a file of megabytes or a million list items is a
mistake or an attack, and PyYAML's pure-Python loader takes minutes and gigabytes
to build it before any check could refuse it. So every file is refused in one line
(docs/reliability.md, "Limits checked before anything runs"):

* above :data:`MAX_BYTES` bytes, before it is read (at most that many bytes are ever read);
* above :data:`MAX_NODES` nodes, counting what aliases expand to (a "billion laughs"
  file of nested aliases is refused, not built), or nested deeper than
  :data:`MAX_DEPTH`: checked on the parser's event stream, before any Python object
  is built, and stopped at the first node beyond the limit.

Parsing uses libyaml's C parser where PyYAML has it (``yaml.CSafeLoader``) and the
pure-Python safe loader otherwise; the limits and their messages are the same
either way. Only safe loaders are used: no file ever executes code.
"""

from __future__ import annotations

from pathlib import Path

import yaml

try:
    from yaml import CSafeLoader as SafeLoader
except ImportError:  # PyYAML built without libyaml
    from yaml import SafeLoader

#: Largest YAML input, in bytes (the largest bundled scenario is about 5 kB).
MAX_BYTES = 1_000_000
#: Most nodes (scalars, lists, mappings; an alias counts the nodes it stands for).
MAX_NODES = 100_000
#: Deepest nesting of lists and mappings.
MAX_DEPTH = 100


class YamlRefused(yaml.YAMLError):
    """Input over a limit; ``str()`` is the one-line reason, ``where`` the field (``yaml``)."""

    where = "yaml"


def read_text(path: str | Path) -> str:
    """The UTF-8 text of ``path``, refused (:class:`YamlRefused`) above :data:`MAX_BYTES` before it is read.

    At most ``MAX_BYTES + 1`` bytes are read, whatever the file is (a device, a pipe, a
    file still growing). ``OSError`` and ``UnicodeDecodeError`` are the caller's to report.
    """
    with open(path, "rb") as stream:
        data = stream.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise YamlRefused(_too_large(path))
    return data.decode("utf-8")


def _too_large(path) -> str:
    try:
        size = f"{Path(path).stat().st_size / 1e6:.3g} MB"
    except OSError:
        size = "more than that"
    return f"the file is {size}; YAML input is limited to {MAX_BYTES / 1e6:g} MB"


def safe_load(text: str):
    """``yaml.safe_load`` with the limits of the module docstring (:class:`YamlRefused` above one)."""
    if len(text) > MAX_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise YamlRefused(f"the text is {len(text.encode('utf-8', 'surrogatepass')) / 1e6:.3g} MB; "
                          f"YAML input is limited to {MAX_BYTES / 1e6:g} MB")
    check_shape(text)
    return yaml.load(text, Loader=SafeLoader)  # noqa: S506 (a safe loader: C or Python)


def check_shape(text: str) -> None:
    """Refuse ``text`` above :data:`MAX_NODES` nodes or :data:`MAX_DEPTH` levels, from the parser's events.

    Raises :class:`YamlRefused`, or the parser's own ``yaml.YAMLError`` for text that is not YAML.
    """
    loader = SafeLoader(text)
    try:
        nodes, depth, starts, sizes = 0, 0, [], {}
        while True:
            event = loader.get_event()
            if event is None or isinstance(event, yaml.StreamEndEvent):
                return
            if isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent)):
                nodes += sizes.get(event.anchor, 1) if isinstance(event, yaml.AliasEvent) else 1
                if isinstance(event, yaml.ScalarEvent) and event.anchor is not None:
                    sizes[event.anchor] = 1
            elif isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                nodes += 1
                depth += 1
                starts.append((event.anchor, nodes))
                if depth > MAX_DEPTH:
                    raise YamlRefused(f"{_line(event)}nested deeper than {MAX_DEPTH} lists and mappings")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
                anchor, start = starts.pop()
                if anchor is not None:  # what an alias of it will stand for
                    sizes[anchor] = nodes - start + 1
            if nodes > MAX_NODES:
                raise YamlRefused(f"{_line(event)}more than {MAX_NODES:,} nodes (counting what aliases stand for); "
                                  "YAML input is limited to that")
    finally:
        loader.dispose()


def _line(event) -> str:
    mark = getattr(event, "start_mark", None)
    return f"at line {mark.line + 1}: " if mark is not None else ""


__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "SafeLoader", "YamlRefused", "check_shape", "read_text", "safe_load"]
