"""What an experiment returns: its markdown text, its JSON record and its figure, so that the CLI
(pymodel.outputs.write_study) writes and prints every experiment the same way."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


@dataclass
class Study:
    stem: str  # file names: <stem>.md, <stem>.json, <stem>.png
    text: str
    record: dict
    plot: Callable[[object], None] | None = None  # draws the figure into the given path
    extra_text: list[str] = field(default_factory=list)
