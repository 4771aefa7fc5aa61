"""Validated configuration: YAML with node marks -> frozen dataclasses, diagnostics with file:line:col."""
