"""Diagnostics: every configuration problem carries file:line:column; the library raises one ConfigError."""

from __future__ import annotations

from dataclasses import dataclass, asdict
from typing import Iterable


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a configuration file. ``line`` and ``column`` are 1-based (0 = unknown)."""

    file: str
    line: int
    column: int
    severity: str  # "error" or "warning"
    code: str  # e.g. "E101"; stable, documented in the README
    message: str

    def format(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.severity}[{self.code}]: {self.message}"

    def as_dict(self) -> dict:
        return asdict(self)


class ConfigError(Exception):
    """Raised with every diagnostic of a file at once; only the CLI prints them and picks the exit code."""

    def __init__(self, diagnostics: Iterable[Diagnostic]):
        self.diagnostics = list(diagnostics)
        super().__init__("\n".join(d.format() for d in self.diagnostics))

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]
