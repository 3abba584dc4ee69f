"""The ``cosim cache`` sub-command: what the on-disk cache holds, and clearing it."""

from __future__ import annotations

import argparse
import json

__all__ = ["register", "CODES"]

CODES = "0  shown (or cleared)\n  2  bad input (an unknown part, a bad SCARA_COSIM_PRECOMPUTE_MAX_MB)"


def _mb(n: int) -> str:
    return f"{n / 1e6:,.1f} MB"


def _cmd_cache(args: argparse.Namespace) -> int:
    from . import cache

    limit = cache.precompute_limit_mb()  # a bad cap is said before anything is shown or removed
    if args.action == "clear":
        which = cache.PARTS if args.all else tuple(args.part or ("precompute",))
        for part in cache.clear(which):
            print(f"{part.name}: removed {part.entries} entries ({_mb(part.bytes)}) from {part.path}")
        return 0
    parts = cache.parts()
    if args.json:
        print(json.dumps({"root": str(cache.root()), "precompute_max_mb": limit,
                          "parts": [{"name": p.name, "path": str(p.path), "entries": p.entries, "bytes": p.bytes}
                                    for p in parts]}, indent=2))  # fmt: skip
        return 0
    print(f"cache: {cache.root()}  (SCARA_COSIM_CACHE)")
    for p in parts:
        cap = f", cap {limit:,.0f} MB (SCARA_COSIM_PRECOMPUTE_MAX_MB)" if p.name == "precompute" else ""
        print(f"  {p.name:<11} {p.entries:>5} entries  {_mb(p.bytes):>12}{cap}")
    print(f"  {'total':<11} {sum(p.entries for p in parts):>5} entries  {_mb(sum(p.bytes for p in parts)):>12}")
    print("cosim cache clear removes the precompute part (--all: every part); each is rebuilt when a run needs it")
    return 0


def register(sub, add) -> None:
    c = add(
        sub,
        "cache",
        "show the on-disk cache (precomputed references and MPC data, built FMUs, the C library); clear it",
        "Show where the cache lives and what each part holds: precompute (the reference and the MPC's per-sample "
        "data, kept least-recently-used within SCARA_COSIM_PRECOMPUTE_MAX_MB), fmu (the built plant FMUs) and "
        "clib (the controller's C library). `cosim cache clear` empties the precompute part, or the named parts, "
        "or with --all every part; runs rebuild what they need.",
        ["cosim cache", "cosim cache clear", "cosim cache clear --all", "cosim cache --json"],
    )
    c.add_argument("action", nargs="?", choices=("show", "clear"), default="show", help="show (default) or clear")
    c.add_argument("part", nargs="*", metavar="PART", help="with clear: precompute, fmu or clib (default precompute)")
    c.add_argument("--all", action="store_true", help="with clear: every part")
    c.add_argument("--json", action="store_true", help="with show: one JSON object")
    c.set_defaults(func=_cmd_cache)
