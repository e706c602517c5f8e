"""The case: its schema (every key with type, unit, default and range), loading a TOML file with `--set`
overrides into a validated `Case`, and the checks of its time step that need no particles."""

from .loading import Case, apply_override, load_case, parse_case, validate

__all__ = ["Case", "apply_override", "load_case", "parse_case", "validate"]
