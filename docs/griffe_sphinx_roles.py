"""A griffe extension for the API reference: the docstrings' Sphinx roles and doctest blocks, as Markdown.

The code's docstrings are numpydoc, read by Python's ``help`` and by IDEs as well as by this site. Two of their
habits do not render in mkdocstrings: roles (``:class:`~cosim.errors.InputError```) and doctest blocks outside an
``Examples`` section. Before the docstrings are parsed this extension turns

- a role whose target is documented on the reference page into a cross-reference (a link), and any other role
  into inline code;
- each run of ``>>>`` lines (with its output) into a fenced ``pycon`` block without its ``# doctest:`` flags.

Which targets are documented is read off ``docs/reference/api.md`` (its ``:::`` blocks and member lists), so a
link is never made to an anchor that does not exist (``mkdocs build --strict`` would fail on it).
"""

from __future__ import annotations

import re
from pathlib import Path

import griffe

API_PAGE = Path(__file__).parent / "reference" / "api.md"
ROLE = re.compile(r":(?:py:)?(class|func|meth|attr|mod|data|exc|obj):`(~?)([^`]+)`")
DOCTEST_FLAG = re.compile(r"\s*#\s*doctest:.*$")


def documented(page: Path = API_PAGE) -> tuple[set[str], set[str]]:
    """``(objects, containers)`` rendered on the page: every object, and those whose members are shown (for a
    class, its public members)."""
    objects: set[str] = set()
    containers: set[str] = set()
    current = None
    listed = False
    for line in page.read_text().splitlines():
        m = re.match(r"^::: ([\w.]+)\s*$", line)
        if m:
            current, listed = m.group(1), False
            objects.add(current)
            continue
        if current and re.match(r"^\s+members:\s*$", line):
            listed = True
            continue
        m = re.match(r"^\s+- (\w+)\s*$", line)
        if current and listed and m:
            objects.add(f"{current}.{m.group(1)}")
            containers.add(f"{current}.{m.group(1)}")
            continue
        if line and not line.startswith(" "):
            if current and not listed:
                containers.add(current)
            current, listed = None, False
    if current and not listed:
        containers.add(current)
    return objects, containers


class SphinxRoles(griffe.Extension):
    """Rewrites every docstring of the loaded package (see the module's docstring)."""

    def __init__(self) -> None:
        super().__init__()
        self.objects, self.containers = documented()

    def _target(self, obj: griffe.Object, name: str) -> str | None:
        scopes = [obj.path]
        parent = obj.parent
        while parent is not None:
            scopes.append(parent.path)
            parent = parent.parent
        candidates = [name] + [f"{s}.{name}" for s in scopes]
        if name.startswith("cosim.") and name.count(".") == 1:  # the package's re-exports
            candidates += [f"cosim.api.{name[6:]}", f"cosim.errors.{name[6:]}"]
        for c in candidates:
            if c in self.objects or any(c.startswith(k + ".") and re.fullmatch(r"[A-Za-z]\w*", c[len(k) + 1:])
                                        and self._is_class(obj, k) for k in self.containers):  # fmt: skip
                return c
        return None

    @staticmethod
    def _is_class(obj: griffe.Object, path: str) -> bool:
        """Whether ``path`` is a class (whose members the page renders), as far as the loaded packages tell."""
        try:
            return obj.modules_collection[path].kind is griffe.Kind.CLASS
        except (KeyError, AttributeError, ValueError):
            return False

    def _roles(self, obj: griffe.Object, text: str) -> str:
        def one(m: re.Match) -> str:
            kind, tilde, name = m.groups()
            label = name.rsplit(".", 1)[-1] if tilde else name
            label += "()" if kind in ("func", "meth") and not label.endswith(")") else ""
            target = self._target(obj, name)
            return f"[`{label}`][{target}]" if target else f"`{label}`"

        return ROLE.sub(one, text)

    @staticmethod
    def _doctests(text: str) -> str:
        out: list[str] = []
        lines = text.splitlines()
        i = 0
        while i < len(lines):
            line = lines[i]
            if line.lstrip().startswith(">>>"):
                indent = line[: len(line) - len(line.lstrip())]
                block = []
                while i < len(lines) and lines[i].strip() and lines[i].startswith(indent):
                    block.append(DOCTEST_FLAG.sub("", lines[i][len(indent):]))
                    i += 1
                out += [f"{indent}```pycon", *(indent + b for b in block), f"{indent}```"]
                continue
            out.append(line)
            i += 1
        return "\n".join(out)

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        stack: list[griffe.Object] = [pkg]
        seen: set[int] = set()
        while stack:
            obj = stack.pop()
            if id(obj) in seen or obj.is_alias:
                continue
            seen.add(id(obj))
            if obj.docstring is not None:
                obj.docstring.value = self._doctests(self._roles(obj, obj.docstring.value))
            stack.extend(m for m in obj.members.values() if not m.is_alias)
