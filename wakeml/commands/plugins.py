"""``python -m wakeml plugins``: every component group, every name, its package and version."""

from wakeml import plugins


def table() -> str:
    """The registered components as a markdown table, one row each."""
    rows = [("group", "name", "package", "version", "target")]
    for kind in plugins.GROUPS:
        for info in plugins.installed(kind):
            rows.append((info.group, info.name, info.package, info.version, info.target))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [
        "| " + " | ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)) + " |" for row in rows
    ]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")
    return "\n".join(lines)


def run(overrides: list[str]) -> int:
    """Print the table; takes no overrides."""
    if overrides:
        print(f"wakeml plugins takes no arguments, got {overrides}")
        return 2
    print(table())
    return 0
