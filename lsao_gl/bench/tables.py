"""What every report prints: the machine it ran on, markdown tables, and the report itself."""
from __future__ import annotations

import datetime
import os
import platform
from pathlib import Path


def machine_description(ctx) -> str:
    """GL renderer and version, CPU model and cores, OS, date: one line for a report header."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (f"{ctx.info['GL_RENDERER']} ({ctx.info['GL_VERSION']}); CPU {cpu}, {os.cpu_count()} cores; "
            f"{platform.system()} {platform.release()}; {datetime.date.today().isoformat()}")


def markdown_table(header, rows) -> list:
    """Lines of a markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def publish(text: str, out=None) -> None:
    """Print a report and, given a path, write it there too (its folder made)."""
    print(text)
    if out is not None:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        print(f"wrote {out}")
