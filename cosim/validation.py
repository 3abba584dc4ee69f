"""Checking files whole: typed models, and the first problem as one line naming the file, the key and the value.

Shared by every file kind (scenario, sweep, tune): the YAML reader, the error formatting with "did you
mean" from the schema, and the judgement of a file's kind from its keys.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from .errors import InputError

__all__ = [
    "check_unique_names",
    "KeyedError",
    "Strict",
    "did_you_mean",
    "file_kind",
    "check_kind",
    "validate_model",
    "register_union_tags",
    "read_yaml",
    "read_text",
    "load_yaml_text",
    "yaml_loader",
]


class KeyedError(ValueError):
    """A cross-field error that knows which key (relative to its model) is wrong."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


class Strict(BaseModel):
    """A block of a file: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", validate_assignment=False)


def did_you_mean(word: str, choices) -> str:
    import difflib

    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=3, cutoff=0.6)
    if close:
        return "; did you mean " + " or ".join(repr(c) for c in close) + "?"
    return ""


def check_unique_names(items, where: str, why: str) -> None:
    """Refuse a list whose items (with a ``name``) repeat a name: the key of the second, and the first's index."""
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        if item.name in seen:
            raise KeyedError(f"{where}[{i}].name", f"{item.name!r} names {where}[{seen[item.name]}] already: {why}")
        seen[item.name] = i


def file_kind(data: Any) -> str | None:
    """``scenario``, ``sweep``, ``tune`` or ``cycle``, judged by a file's top-level keys (None: none of these);
    ``results`` for a run's ``summary.json``, which no command takes as input."""
    if not isinstance(data, dict):
        return None
    keys = set(data)
    if {"status", "provenance", "timing"} <= keys:
        return "results"
    if keys & {"space", "evaluate", "objective", "sampler"}:
        return "tune"
    if keys & {"wirings", "cases", "scales"}:
        return "cycle"
    if keys & {"grid", "variants", "montecarlo", "pivot", "where"} and not keys & {"controller", "trajectory"}:
        return "sweep"
    if keys & {"controller", "trajectory", "duration", "name", "plant", "specs"}:
        return "scenario"
    return None


COMMAND_OF = {"scenario": "cosim run", "sweep": "cosim sweep", "tune": "cosim tune", "cycle": "cosim cycle"}


def check_kind(data: Any, expected: str, file: str) -> None:
    """Refuse a file of another kind, naming the command that takes it."""
    kind = file_kind(data)
    if kind == "results":
        raise InputError(f"this is a run's summary (a results file), not a {expected} file: the scenario it ran is "
                         "scenario.resolved.yaml beside it, and cosim report shows the run", file=file)  # fmt: skip
    if kind is not None and kind != expected:
        raise InputError(f"this is a {kind} file, not a {expected} file: use {COMMAND_OF[kind]}", file=file)


# -- errors ------------------------------------------------------------------
TRAJECTORY_KINDS = ("extend_retract", "waypoints", "segments")  # the trajectory union's discriminator tags


def _trajectory_tag(loc: tuple, i: int) -> bool:
    """Whether ``loc[i]`` is the trajectory union's tag pydantic puts after ``trajectory`` (``segments`` is also
    a key of that kind: the tag is the one not followed by an index)."""
    if loc[i] not in TRAJECTORY_KINDS or i == 0 or loc[i - 1] != "trajectory":
        return False
    nxt = loc[i + 1] if i + 1 < len(loc) else None
    return not (isinstance(nxt, int) or (isinstance(nxt, str) and nxt.startswith("[")))


def _key(loc: tuple) -> str:
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part.startswith("["):
            out += part
        elif not part or part in _UNION_TAGS or _trajectory_tag(loc, i):
            continue  # pydantic's union/discriminator tags are not keys of the file
        else:
            out += ("." if out else "") + str(part)
    return out


# pydantic names a union's alternative in an error's location; such a name is no key of the file.
# Files of other kinds add theirs (cosim.studies.schema).
_UNION_TAGS: tuple[str, ...] = ()


def register_union_tags(*names: str) -> None:
    """Alternatives of unions in another file kind's models, left out of error keys."""
    global _UNION_TAGS
    _UNION_TAGS = tuple(dict.fromkeys(_UNION_TAGS + names))


def _fields_at(model: Any, loc: tuple) -> list[str]:
    """The keys the schema allows at ``loc`` (a pydantic error location) below ``model``."""
    import typing

    for part in loc:
        if isinstance(part, int) or part in _UNION_TAGS or part in ("extend_retract", "waypoints"):
            continue
        field = getattr(model, "model_fields", {}).get(part)
        if field is None:
            continue  # a key of a mapping of blocks (a searched key, a variant's name)
        ann = field.annotation
        stack, subs = [ann], []
        while stack:  # through Optional, Annotated, list[...] and unions
            a = stack.pop()
            if isinstance(a, type) and issubclass(a, BaseModel):
                subs.append(a)
            else:
                stack.extend(typing.get_args(a))
        if not subs:
            return []
        model = subs[0]  # unions of blocks: the first alternative's keys
    return list(getattr(model, "model_fields", {}))


def _point_input(errors: list) -> list:
    for e in errors:
        if e["type"] == "extra_forbidden":
            continue
        if isinstance(e.get("input"), dict):
            return list(e["input"])
    keys = []
    for e in errors:
        if e["type"] == "extra_forbidden" and e["loc"][-1] not in keys:
            keys.append(e["loc"][-1])
    return keys


def _format(exc: ValidationError, root: Any) -> tuple[str, str]:
    errors = exc.errors()

    # A union reports one error list per alternative: keep the alternative
    # that came closest (fewest errors), then the deepest error in it.
    def member(e):
        loc = tuple(e["loc"])
        for i, part in enumerate(loc):
            if part in _UNION_TAGS:
                return loc[:i], part
        return None

    counts: dict = {}
    for e in errors:
        counts[member(e)] = counts.get(member(e), 0) + 1

    def mismatch(e) -> bool:  # an alternative of another shape altogether (a word where a block was given)
        shaped = isinstance(e.get("input"), (dict, list))
        return member(e) is not None and shaped and not e["type"].startswith("missing")

    def rank(e):
        # a misspelt key is both missing and unknown: name the unknown one, with the suggestion
        misspelt = 0 if e["type"] == "extra_forbidden" else 1
        other_shape = mismatch(e) and e["type"] != "extra_forbidden"
        return (other_shape, counts[member(e)] if member(e) else 0, -len(e["loc"]), misspelt)

    err = min(errors, key=rank)
    if member(err) is not None:  # a waypoint with keys of neither form: say so, not "missing theta1_deg"
        err = next((e for e in errors if member(e) == member(err) and e["type"] == "extra_forbidden"), err)
    loc = tuple(err["loc"])
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, KeyedError):
        return _key(loc + tuple(cause.key.replace("[", ".[").split("."))), str(cause)
    key = _key(loc)
    msg = err["msg"].removeprefix("Value error, ")
    value = err.get("input")
    if err["type"] == "extra_forbidden":
        if any(part in ("JointPoint", "PolarPoint") for part in loc):  # a waypoint of neither form
            return key, (
                f"unknown key: a waypoint is {{t, theta1_deg, theta2_deg}} (joint angles) or {{t, R, phi_deg}} "
                f"(polar), got {{{', '.join(map(str, _point_input(errors)))}}}"
            )
        allowed = _fields_at(root, loc[:-1])
        hint = did_you_mean(loc[-1], allowed)
        if not hint:
            hint = f" (expected one of {', '.join(allowed)})" if 0 < len(allowed) <= 10 else " (not allowed here)"
        return key, "unknown key" + hint
    if err["type"] == "missing":
        return key, "required key is missing"
    if err["type"] == "string_pattern_mismatch" and loc and loc[-1] == "name" and "segments" in loc:
        return key, f"expected a name of letters, digits and '_', not starting with a digit (got {value!r})"
    if err["type"] == "string_pattern_mismatch":  # the names that become file and folder names
        return key, f"expected letters, digits, '_', '.' and '-', not starting with '.' (got {value!r})"
    if isinstance(value, str) and len(value) > 200:
        value = value[:200] + "..."
    if isinstance(value, dict):
        return key, msg
    return key, f"{msg} (got {value!r})"


def validate_model(model: type[BaseModel], data: Any, file: str, kind: str, key_prefix: str = "") -> Any:
    """``data`` validated as ``model`` (a file of ``kind``); the first problem as one :class:`InputError`."""
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping of keys at top level, got {type(data).__name__}", file=file)
    check_kind(data, kind, file)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        key, msg = _format(exc, model)
        err = next(iter(exc.errors()), {})
        value = err.get("input") if not isinstance(err.get("input"), dict) else None
        raise InputError(msg, file=file, key=(key_prefix + key) if key else None, value=value) from None


MAX_YAML_BYTES = 1_000_000  # a scenario, sweep or tune file is a few kB; tables come as CSV
MAX_YAML_NODES = 200_000  # nodes of the document with every alias expanded (an alias bomb has billions)


class _Loader(yaml.SafeLoader):
    """YAML 1.1 reads ``2.2e4`` (no dot, no exponent sign) as a string; read it as the number it means. A key
    given twice is an error (YAML takes the last silently), and so is a document whose aliases expand it past
    ``MAX_YAML_NODES`` nodes."""

    def compose_document(self):
        node = super().compose_document()
        _expanded_size(node)
        return node

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                line = key_node.start_mark.line + 1
                try:
                    if key in seen:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"key {key!r} given twice (lines {seen[key]} and {line})", key_node.start_mark
                        )
                    seen[key] = line
                except TypeError:  # an unhashable key: the base class says so
                    continue
        return super().construct_mapping(node, deep=deep)


def _expanded_size(root) -> int:
    """Nodes of the document with aliases expanded, counted over the node graph (each node once, memoised)."""
    sizes: dict[int, int] = {}
    open_: set[int] = set()  # begun, not finished: met again below itself, the alias refers to itself
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes:
            continue
        if not done and id(node) in open_:
            raise yaml.composer.ComposerError(
                None, None, "an alias refers to the node that holds it (a recursive document)", node.start_mark
            )
        children = [c for pair in node.value for c in pair] if isinstance(node, yaml.MappingNode) else (
            node.value if isinstance(node, yaml.SequenceNode) else [])  # fmt: skip
        if not done:
            open_.add(id(node))
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
            continue
        sizes[id(node)] = n = 1 + sum(sizes.get(id(c), 1) for c in children)
        if n > MAX_YAML_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"its aliases expand it past {MAX_YAML_NODES} nodes (an alias bomb?)", node.start_mark
            )
    return sizes[id(root)]


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml_text(text: str, file: str) -> Any:
    """YAML text read safely (see :class:`_Loader`), any problem one :class:`InputError` naming ``file``."""
    if len(text) > MAX_YAML_BYTES:
        raise InputError(f"{len(text)} bytes: larger than any scenario, sweep or tune file (at most "
                         f"{MAX_YAML_BYTES})", file=file)  # fmt: skip
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark else ""
        raise InputError(f"{where}not valid YAML ({getattr(exc, 'problem', exc)})", file=file) from None
    except (ValueError, OverflowError, RecursionError) as exc:  # e.g. an integer of 5,000 digits
        raise InputError(f"not valid YAML ({str(exc).split(';')[0]})", file=file) from None


def read_text(path: str | Path, limit: int = MAX_YAML_BYTES) -> str:
    """A text file read whole, or :class:`InputError`: missing, a directory, too large, not UTF-8."""
    path = Path(path)
    if path.is_dir():
        raise InputError("a directory, not a file", file=str(path))
    if not path.is_file():
        raise InputError("file not found", file=str(path))
    try:
        size = path.stat().st_size
        if size > limit:
            raise InputError(f"{size} bytes: larger than expected (at most {limit})", file=str(path))
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read it ({exc.strerror or exc})", file=str(path)) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                         file=str(path)) from None  # fmt: skip


def read_yaml(path: str | Path) -> Any:
    return load_yaml_text(read_text(path), str(path))


yaml_loader = _Loader  # the loader --set values are read with too
