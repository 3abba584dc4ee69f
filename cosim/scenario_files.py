"""Scenario files: overrides (--set), overlays (--overlay) and loading, on top of the scenario's model."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel

from .errors import InputError
from .scenario import BLOCKS_OF_KIND, KIND_BLOCKS, Scenario, parse_scenario
from .validation import check_kind, file_kind, read_yaml
from .validation import yaml_loader as _Loader

__all__ = ["apply_overrides", "load_scenario", "derive", "overrides_tag", "load_overlay"]


# two spellings of one setting: an override of either replaces the other (a variant with ``sharing: false`` on a
# base that says ``amplifiers: [[1, 2]]`` rewires it, as it did before amplifiers existed)
_SPELLINGS = {"controller.sharing": "controller.amplifiers", "controller.amplifiers": "controller.sharing"}


def apply_overrides(data: dict, overrides: list[str] | dict[str, Any], file: str = "--set") -> dict:
    """Apply ``key.sub=value`` overrides (values parsed as YAML) to a copy of ``data``.

    A part that is a whole number indexes a list (``controller.mpc.R.0=1e-4``);
    a list the data does not have yet is first taken from the schema's default.
    """
    data = json.loads(json.dumps(data))
    items = overrides.items() if isinstance(overrides, dict) else [_split(o, file) for o in overrides]
    for key, value in items:
        parts = key.split(".")
        node: Any = data
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise InputError(
                        f"expected a list index 0..{len(node) - 1} at {part!r} (got {value!r})", file=file, key=key
                    )
                part = int(part)
            elif not isinstance(node, dict):
                raise InputError(f"cannot set inside a {type(node).__name__}", file=file, key=key)
            if last:
                node[part] = value
                other = _SPELLINGS.get(key)
                if other is not None and isinstance(node, dict):
                    node.pop(other.rsplit(".", 1)[1], None)
                break
            child = node[part] if isinstance(node, list) else node.get(part)
            if child is None and parts[depth + 1].isdigit():
                child = _schema_default(parts[: depth + 1], data)
                if child is None:
                    raise InputError("cannot index: the schema has no default list here", file=file, key=key)
                child = list(child)
            elif child is None:
                child = {}
            node[part] = child
            node = child
    return data


def _schema_default(parts: list[str], data: Any = None) -> Any:
    """The schema's default value at a dotted path (through optional sub-blocks), or None; the MPC's weights
    default per plant model (``data``'s)."""
    import typing

    from .scenario import LTI_TUNING, MPC_WEIGHTS

    model = (data.get("plant") or {}).get("model", "scara") if isinstance(data, dict) else "scara"
    if parts[:2] == ["controller", "mpc"] and len(parts) == 3 and parts[2] in ("Q", "P", "R", "Q_arm"):
        weights = MPC_WEIGHTS.get(model, MPC_WEIGHTS["scara"])
        return list(weights["Q" if parts[2] == "P" else parts[2]])
    if parts[:2] == ["controller", "lti"] and len(parts) == 3 and parts[2] in ("kp", "notch_hz"):
        tuning = LTI_TUNING.get(model, LTI_TUNING["scara"])
        d = tuning[parts[2]]
        return list(d) if isinstance(d, list) else [d] * len(tuning["kp"])  # kp: one per motor

    model: Any = Scenario
    for i, part in enumerate(parts):
        field = getattr(model, "model_fields", {}).get(part)
        if field is None:
            return None
        if i == len(parts) - 1:
            d = field.get_default(call_default_factory=True)
            return list(d) if isinstance(d, tuple) else d
        ann = field.annotation
        subs = [a for a in typing.get_args(ann) or (ann,) if isinstance(a, type) and issubclass(a, BaseModel)]
        if not subs:
            return None
        model = subs[0]
    return None


def _split(item: str, file: str) -> tuple[str, Any]:
    if "=" not in item:
        raise InputError(f"expected KEY=VALUE, got {item!r}", file=file)
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise InputError(f"expected a dotted key such as controller.mpc.Ns, got {key!r}", file=file)
    if len(raw) > 10_000:
        raise InputError(f"{key}: a value of {len(raw)} characters (at most 10000)", file=file)
    try:
        value = yaml.load(raw, Loader=_Loader) if raw.strip() else ""  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError:
        value = raw
    except (ValueError, OverflowError, RecursionError) as exc:  # e.g. an integer of 5,000 digits
        raise InputError(f"{key}: cannot read {raw[:40]!r}... ({str(exc).split(';')[0]})", file=file) from None
    return key, value


def load_scenario(
    path: str | Path,
    overrides: list[str] | dict[str, Any] | None = None,
    overlay: str | Path | dict[str, Any] | None = None,
) -> tuple[Scenario, Path]:
    """Read, override and validate a scenario file. Returns the scenario and its folder.

    ``overlay``: a YAML file (such as a tuning's ``best.yaml``) or a mapping of dotted-key
    overrides, applied before ``overrides`` (``["key=value", ...]`` or ``{key: value}``).
    The scenario remembers both (:meth:`Scenario.source`).
    """
    path = Path(path)
    data = read_yaml(path)
    if isinstance(data, dict):
        check_kind(data, "scenario", str(path))
    base = path.resolve().parent
    src = {
        "file": str(path),
        "base_dir": str(base),
        "overlay": str(overlay) if isinstance(overlay, (str, Path)) else None,
        "set": list(overrides) if isinstance(overrides, list) else [],
    }
    return derive(data, src, overlay, overrides), base


def derive(data: Any, src: dict, overlay=None, overrides=None) -> Scenario:
    """A scenario from plain ``data`` with ``overlay`` and then ``overrides`` applied; ``src`` says where
    ``data`` came from (``file``, ``base_dir``, and ``overrides`` it already had)."""
    file = src.get("file") or "<scenario>"
    flat: dict[str, Any] = dict(src.get("overrides") or {})
    for layer, where in ((overlay, "overlay"), (overrides, "--set")):
        if layer is None:
            continue
        if isinstance(layer, (str, Path)):
            where, layer = str(layer), load_overlay(layer)
        if not isinstance(data, dict):
            raise InputError("expected a mapping of keys at top level", file=file)
        items = list(layer.items()) if isinstance(layer, dict) else [_split(o, where) for o in layer]
        data = apply_overrides(data, layer, file=where)
        data = drop_other_kinds_blocks(data, [k for k, _ in items])
        for k, v in items:
            flat.pop(k, None)  # a later layer's value of a key is the one in force, and comes last
            flat[k] = v
    scn = parse_scenario(data, file=file)
    scn._source = {**src, "overrides": json.loads(json.dumps(flat, default=str))}
    return scn


def drop_other_kinds_blocks(data: Any, keys: list[str]) -> Any:
    """After a layer that sets ``controller.kind``: the base's blocks of the other kinds are dropped (the layer's
    own keys stay, and are judged), so that ``--set controller.kind=lti`` on an MPC scenario just works."""
    ctrl = data.get("controller") if isinstance(data, dict) else None
    if "controller.kind" not in keys or not isinstance(ctrl, dict) or ctrl.get("kind") not in BLOCKS_OF_KIND:
        return data
    keep = BLOCKS_OF_KIND[ctrl["kind"]]
    given = {k.split(".")[1] for k in keys if k.startswith("controller.") and k.count(".") >= 1}
    ctrl = {k: v for k, v in ctrl.items() if k not in KIND_BLOCKS or k in keep or k in given}
    return {**data, "controller": ctrl}


def overrides_tag(overrides: dict[str, Any]) -> str:
    """A short, stable name for a set of overrides: 8 hex digits of their canonical JSON."""
    text = json.dumps(overrides, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def load_overlay(path: str | Path) -> dict[str, Any]:
    """A file of ``dotted.key: value`` overrides; nested mappings are flattened to dotted keys."""
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping of dotted keys to values, got {type(data).__name__}", file=str(path))
    kind = file_kind(data)
    if kind in ("sweep", "tune", "results") or (kind == "scenario" and {"name", "duration"} <= set(data)
                                                  and set(data) & {"controller", "trajectory", "plant"}):  # fmt: skip
        what = {"sweep": "a sweep file", "tune": "a tune file", "results": "a run's summary"}.get(kind)
        what = what or "a whole scenario"
        raise InputError(f"{what}, not an overlay: an overlay holds only the keys to change (as identified.yaml and "
                         "best.yaml do); run a scenario with cosim run, or keep only its keys that differ",
                         file=str(path))  # fmt: skip

    def flat(d: dict, prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in d.items():
            if not isinstance(k, (str, int)) or not str(k) or any(not p for p in str(k).split(".")):
                raise InputError(f"expected a dotted key such as controller.mpc.Ns, got {k!r}", file=str(path))
            out.update(flat(v, f"{prefix}{k}.") if isinstance(v, dict) and v else {f"{prefix}{k}": v})
        return out

    return flat(data)
