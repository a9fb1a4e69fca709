"""The layering of the package: data flows one way, and lower layers never import higher ones.

Every import counts, wherever it stands: at the top of a module, inside a function
(a lazy import is still a dependency) and under ``if TYPE_CHECKING`` (a lower layer
that needs a higher layer's type is a layering problem: move the type down).
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "fuzzy_sm"

#: From the bottom up. A component is a top-level module or subpackage of fuzzy_sm.
LAYERS = [
    # import nothing above; bundled: where the bundled models, scenarios and sweeps are
    ("core", {"errors", "_arrays", "_version", "_versions", "_gl", "_ffmpeg", "_callable", "log", "chunked", "files",
              "locks", "stops", "yaml_input", "registry", "plugins", "bundled", "compiled", "kernel_cache"}),
    ("models", {"fuzzy", "plants", "metrics"}),  # fuzzy systems, analytic plants, metric definitions
    ("signals and configuration", {"sim", "schema"}),  # expressions, references, disturbances; config blocks
    ("controllers", {"control"}),
    ("engine", {"engine"}),  # the closed loop and the batch
    ("outputs", {"plots", "render", "provenance"}),  # read a log
    ("scenario", {"scenario"}),  # YAML -> everything below
    # ladder: the robustness ladders (runs every contender up a ladder; reproduce reads its section);
    # fair: equal-budget comparisons (compare + tune); reproduce_tuned: the pages' tuned column (fair + reproduce)
    # tuned_sections: the tuned section kept beside its page
    ("runs and reports", {"runner", "compare", "sweep", "tune", "ladder", "reproduce", "fair", "reproduce_tuned",
                          "tuned_sections"}),
    # envs: every scenario as a dm_env environment; it loads scenarios through the API
    ("front", {"api", "api_run", "api_scenario", "api_compare", "gym", "cli", "__main__", "__init__", "envs"}),
]


def component(module: str) -> str:
    """``fuzzy_sm.sim.signals`` -> ``sim``; ``fuzzy_sm`` -> ``__init__``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def module_name(path: Path) -> str:
    relative = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(relative.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path) -> set[str]:
    """Every fuzzy_sm module ``path`` imports, anywhere in it."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.split(".")[0] == "fuzzy_sm"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "fuzzy_sm":
                continue
            if node.module is None:  # from . import plants: the names are the modules imported
                found |= {f"{target}.{alias.name}" for alias in node.names}
            else:
                found.add(target)
    return found


def layer_of(name: str) -> int:
    for index, (_, members) in enumerate(LAYERS):
        if name in members:
            return index
    raise AssertionError(f"{name} has no layer in tests/test_layers.py: place it")


def edges() -> set[tuple[str, str, str]]:
    """``(importing component, imported component, file)`` across components."""
    found = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        source = component(module_name(path))
        for target in imports(path):
            if component(target) != source:
                found.add((source, component(target), path.relative_to(PACKAGE.parent).as_posix()))
    return found


def test_every_module_has_a_layer():
    for path in PACKAGE.rglob("*.py"):
        layer_of(component(module_name(path)))


def test_lower_layers_never_import_higher_ones():
    upward = [f"{file}: {LAYERS[layer_of(a)][0]} ({a}) imports {LAYERS[layer_of(b)][0]} ({b})"
              for a, b, file in edges() if layer_of(b) > layer_of(a)]
    assert not upward, "\n".join(sorted(upward))


def test_no_import_cycle_between_components():
    graph: dict[str, set[str]] = {}
    for a, b, _ in edges():
        graph.setdefault(a, set()).add(b)

    def reaches(start, goal, seen):
        for nxt in graph.get(start, ()):
            if nxt == goal or (nxt not in seen and reaches(nxt, goal, seen | {nxt})):
                return True
        return False

    cycles = sorted(a for a in graph if reaches(a, a, {a}))
    assert not cycles, f"components on an import cycle: {cycles}"


def test_the_checker_sees_lazy_and_type_only_imports(tmp_path, monkeypatch):
    fake = tmp_path / "fuzzy_sm"
    (fake / "plants").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "plants" / "__init__.py").write_text("")
    (fake / "plants" / "base.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..engine.loop import ClosedLoop\n"
        "def f():\n    from .. import scenario\n")
    monkeypatch.setattr(__import__(__name__), "PACKAGE", fake)
    assert {b for a, b, _ in edges()} == {"engine", "scenario"}
