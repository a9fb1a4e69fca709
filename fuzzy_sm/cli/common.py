"""What the commands share: the console, number formatting, the metrics table (progress: :mod:`.progress`)."""

from __future__ import annotations


def _console():
    from rich.console import Console

    console = Console(highlight=False)
    if not console.is_terminal:  # piped or captured: rich would assume 80 columns and cut the tables
        console = Console(highlight=False, width=110)
    return console


def _format(value, digits=4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def metrics_table(document: dict):
    """The run's metrics: a row per tracked output, a column per metric registered with a ``column``."""
    from rich.markup import escape
    from rich.table import Table

    from ..metrics import metrics_of

    columns = [(name, m.column) for name, m in metrics_of("output") if m.column]
    table = Table(title=f"{document['scenario']}: {document['status']}", title_justify="left")
    table.add_column("output", justify="left")
    for _, heading in columns:
        table.add_column(escape(heading), justify="right")
    for name, m in document["outputs"].items():
        table.add_row(name, *(_format(m.get(key)) for key, _ in columns))
    control = document["control"]
    table.caption = "control: " + ", ".join(
        f"{m.label} = {_format(control.get(name))}" + (f" {m.unit}" if m.unit else "")
        for name, m in metrics_of("control") if name in control or not m.limited)
    table.caption_justify = "left"
    return table
