"""Case loading: TOML text + `--set` overrides -> a validated `Case`, or a `CaseError` naming the key.

Only structure, types and ranges are checked here; whether the geometry fits and the time step is stable is
checked in `geometry.py` and `timestep.py`, still before any output is written.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from ..errors import CaseError
from .schema import LIST_SECTIONS, REQUIRED_SECTIONS, SECTIONS, Key


@dataclass
class Case:
    """A validated case: one namespace per section (`case.time.dt`), lists for [[arrays]] (`case.fluid[0].x`)."""

    sections: dict
    text: str = ""
    path: str = ""
    overrides: list[str] = field(default_factory=list)

    def __getattr__(self, name):
        try:
            return self.__dict__["sections"][name]
        except KeyError:
            raise AttributeError(name) from None

    def as_dict(self) -> dict:
        out = {}
        for name, value in self.sections.items():
            if isinstance(value, list):
                out[name] = [dict(vars(v)) for v in value]
            else:
                out[name] = dict(vars(value))
        return out

    def to_json(self) -> str:
        return json.dumps(self.as_dict(), indent=1, sort_keys=True)

    @property
    def spacing(self) -> float:
        return self.particles.spacing


def read_input(path: str | Path, what: str = "case file") -> str:
    """A user's input file's text, or a CaseError saying it does not exist or cannot be read."""
    try:
        return Path(path).read_text()
    except FileNotFoundError:
        raise CaseError(f"{what} {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as e:
        raise CaseError(f"{what} {str(path)!r} cannot be read: {e}") from None


def load_case(path: str | Path, overrides: list[str] | None = None) -> Case:
    """Read a case file, apply `KEY=VALUE` overrides, validate."""
    path = Path(path)
    return parse_case(read_input(path), overrides or [], name=path.stem, path=str(path))


def parse_case(text: str, overrides: list[str] | None = None, name: str = "case", path: str = "") -> Case:
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"{path or 'case'}: not valid TOML: {e}") from None
    overrides = list(overrides or [])
    for item in overrides:
        apply_override(raw, item)
    case = validate(raw)
    case.text = text
    case.path = path
    case.overrides = overrides
    if not case.case.name:
        case.case.name = name
    return case


_INDEXED = re.compile(r"^([A-Za-z_]+)\[(\d+)\]$")


def apply_override(raw: dict, item: str) -> None:
    """`section.key=VALUE` or `section[i].key=VALUE`; VALUE is TOML (a bare word is taken as a string)."""
    if "=" not in item:
        raise CaseError(f"--set {item!r}: expected KEY=VALUE, for example --set particles.spacing=0.01")
    key, _, value_text = item.partition("=")
    key = key.strip()
    parts = key.split(".")
    if len(parts) != 2:
        raise CaseError(f"--set {key!r}: expected section.key (for example time.end), got {len(parts)} parts")
    try:
        value = tomllib.loads(f"v = {value_text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = value_text.strip()
    section, name = parts
    m = _INDEXED.match(section)
    if m:
        section, index = m.group(1), int(m.group(2))
        if section not in LIST_SECTIONS:
            raise CaseError(f"--set {key!r}: {section!r} is not an array section ({_suggest(section, LIST_SECTIONS)})")
        items = raw.get(section)
        if not isinstance(items, list) or index >= len(items):
            n = len(items) if isinstance(items, list) else 0
            raise CaseError(f"--set {key!r}: the case has {n} [[{section}]] item(s); index {index} is out of range")
        _check_known(name, [k.name for k in LIST_SECTIONS[section][1]], f"--set {key}: [[{section}]]")
        items[index][name] = value
        return
    if section not in SECTIONS:
        raise CaseError(f"--set {key!r}: unknown section {section!r}{_suggestion(section, SECTIONS)}")
    _check_known(name, [k.name for k in SECTIONS[section][1]], f"--set {key}: [{section}]")
    table = raw.setdefault(section, {})
    if not isinstance(table, dict):
        raise CaseError(f"--set {key!r}: [{section}] in the case file is not a table")
    table[name] = value


def _suggestion(word: str, options) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _suggest(word: str, options) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f"did you mean {close[0]!r}?" if close else "valid: " + ", ".join(sorted(options))


def _check_known(name: str, valid: list[str], where: str) -> None:
    if name not in valid:
        raise CaseError(f"{where}: unknown key {name!r}{_suggestion(name, valid)}; valid keys: {', '.join(valid)}")


def validate(raw: dict) -> Case:
    raw = copy.deepcopy(raw)
    for section in raw:
        if section not in SECTIONS and section not in LIST_SECTIONS:
            valid = list(SECTIONS) + list(LIST_SECTIONS)
            raise CaseError(f"unknown section [{section}]{_suggestion(section, valid)}; valid: {', '.join(valid)}")
    for section in REQUIRED_SECTIONS:
        if section not in raw:
            brackets = f"[[{section}]]" if section in LIST_SECTIONS else f"[{section}]"
            raise CaseError(f"missing section {brackets}")
    sections = {}
    for section, (_, keys) in SECTIONS.items():
        table = raw.get(section, {})
        if not isinstance(table, dict):
            raise CaseError(f"[{section}] must be a table of keys, got {type(table).__name__}")
        sections[section] = _validate_table(table, keys, f"{section}")
    for section, (_, keys) in LIST_SECTIONS.items():
        items = raw.get(section, [])
        if isinstance(items, dict):
            items = [items]
        if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
            raise CaseError(f"[[{section}]] must be an array of tables")
        if section in REQUIRED_SECTIONS and not items:
            raise CaseError(f"at least one [[{section}]] is required")
        sections[section] = [_validate_table(t, keys, f"{section}[{i}]") for i, t in enumerate(items)]
    return Case(sections)


def _validate_table(table: dict, keys: list[Key], where: str) -> SimpleNamespace:
    by_name = {k.name: k for k in keys}
    for name in table:
        _check_known(name, list(by_name), f"[{where.split('[')[0]}]" if "[" not in where else where)
    values = {}
    for k in keys:
        if k.name in table:
            values[k.name] = _check_value(k, table[k.name], f"{where}.{k.name}")
        elif k.required:
            raise CaseError(f"{where}.{k.name} is required: {k.doc}")
        else:
            values[k.name] = copy.deepcopy(k.default)
    return SimpleNamespace(**values)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_value(k: Key, v, where: str):
    unit = f" {k.unit}" if k.unit else ""
    if k.kind == "float":
        if not _is_number(v):
            raise CaseError(f"{where} must be a number{unit}, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            raise CaseError(f"{where} must be finite, got {v!r}")
        _check_range(k, v, where)
    elif k.kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise CaseError(f"{where} must be an integer, got {v!r}")
        _check_range(k, v, where)
    elif k.kind == "bool":
        if not isinstance(v, bool):
            raise CaseError(f"{where} must be true or false, got {v!r}")
    elif k.kind == "str":
        if not isinstance(v, str):
            raise CaseError(f"{where} must be a string, got {v!r}")
    elif k.kind == "points":
        if (not isinstance(v, list) or not all(isinstance(c, list) and len(c) == 2 and all(_is_number(e) for e in c)
                                               for c in v)):
            raise CaseError(f"{where} must be a list of [x, y] points{unit}, got {v!r}")
        v = [[float(e) for e in c] for c in v]
        if not all(math.isfinite(e) for c in v for e in c):
            raise CaseError(f"{where} must be finite, got {v!r}")
    elif k.kind in ("vector", "interval"):
        if not isinstance(v, list) or len(v) != k.length or not all(_is_number(c) for c in v):
            raise CaseError(f"{where} must be a list of {k.length} numbers{unit}, got {v!r}")
        v = [float(c) for c in v]
        if not all(math.isfinite(c) for c in v):
            raise CaseError(f"{where} must be finite, got {v!r}")
        if k.kind == "interval" and not v[0] < v[1]:
            raise CaseError(f"{where} must be [low, high] with low < high, got {v!r}")
    if k.choices is not None and v not in k.choices:
        raise CaseError(f"{where} must be one of {k.range_text()}, got {v!r}{_suggestion(str(v), [str(c) for c in k.choices])}")
    return v


def _check_range(k: Key, v, where: str) -> None:
    bad = (k.low is not None and (v < k.low or (k.low_open and v == k.low))) or (
        k.high is not None and (v > k.high or (k.high_open and v == k.high))
    )
    if bad:
        unit = f" {k.unit}" if k.unit else ""
        raise CaseError(f"{where} = {v!r} is out of range: allowed {k.range_text()}{unit}")
