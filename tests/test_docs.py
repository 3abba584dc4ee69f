"""The documentation runs: every shell and Python block of the README and the docs, the site builds strictly,
the generated reference pages match the code, and no user-facing text talks about how the project was made.

Blocks run page by page in a fresh folder (the repository's scenarios and benchmarks linked in, the docs
copied), in order, so a page's later commands see what its earlier ones wrote. In the default set, sweeps
and studies run shortened (0.3 s runs, one trial), and so do the runs of blocks marked
``<!-- docs-test: slow -->``; ``python -m pytest -m slow`` runs everything as written.
``<!-- docs-test: slow-only (why) -->`` marks a block whose shortened form another test runs (a benchmark),
``<!-- docs-test: skip (why) -->`` one that cannot run here (the test suite itself). ``pip install`` steps
are left out: the suite runs in the installed package.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FENCE = re.compile(r"(?P<mark><!-- docs-test: (?P<what>[^>]*?) -->\n)?```(?P<lang>bash|python)\n(?P<body>.*?)```", re.S)
SHORT_S = 0.3
BLOCK_S = 3600  # a command that hangs fails its page instead of holding the suite


def blocks(page: Path) -> list[tuple[str, str, str]]:
    """``(lang, body, mark)`` of every runnable block of a page, in order."""
    return [(m["lang"], m["body"], m["what"] or "") for m in FENCE.finditer(page.read_text())]


def _commands(body: str) -> list[str]:
    out, cont = [], ""
    for line in body.splitlines():
        line = re.sub(r"\s+#.*$", "", line).strip() if not line.lstrip().startswith("#") else ""
        if not line:
            continue
        if line.endswith("\\"):
            cont += line[:-1] + " "
            continue
        for part in (cont + line).split("&&"):  # `pip install -e . && cosim run ...`: the run
            if part.strip() and not part.strip().startswith("pip install"):
                out.append(part.strip())
        cont = ""
    return out


def _shorten_file(src: Path, work: Path, trials: bool) -> Path:
    """A copy of a sweep or tune file whose runs last SHORT_S, fewer of them (base made absolute)."""
    data = yaml.safe_load(src.read_text())
    data["set"] = {**(data.get("set") or {}), "duration": SHORT_S}
    # two values of each swept key and two draws: every kind of run the file makes, few of them
    target = data.get("evaluate") if trials else data
    if target is not None:
        for key, values in (target.get("grid") or {}).items():
            target["grid"][key] = values[:2]
        if target.get("montecarlo"):
            target["montecarlo"]["draws"] = min(2, target["montecarlo"].get("draws", 1))
    here = src.resolve().parent
    if data.get("base"):
        data["base"] = str(here / data["base"])
    for v in (data.get("variants") or {}).values():
        if v and v.get("base"):
            v["base"] = str(here / v["base"])
    dst = work / f".short_{src.name}"
    dst.write_text(yaml.safe_dump(data, sort_keys=False))
    return dst


def _shortened(cmd: str, work: Path, slow: bool = False) -> str:
    """The default set's form of a command: sweeps and studies on 0.3 s runs, a study of one trial; the runs
    of a slow block 0.3 s long."""
    parts = shlex.split(cmd)
    if slow and parts[:2] == ["cosim", "run"]:
        return shlex.join([*parts, "--set", f"duration={SHORT_S}"])
    if parts[:2] in (["cosim", "sweep"], ["cosim", "tune"]):
        parts[2] = str(_shorten_file(work / parts[2], work, parts[1] == "tune"))
        if parts[1] == "tune":
            i = parts.index("--trials") if "--trials" in parts else None
            if i is not None:
                parts[i + 1] = "1"
        parts += ["--quiet"]
    return shlex.join(parts)


def _workdir(tmp: Path) -> Path:
    """A fresh folder: the scenarios and benchmarks linked in (read only), a copy of the docs (commands
    may write figures there)."""
    import shutil

    for name in ("scenarios", "benchmarks"):
        (tmp / name).symlink_to(ROOT / name)
    shutil.copytree(ROOT / "docs", tmp / "docs")
    return tmp


def _run_page(page: Path, tmp: Path, slow: bool) -> None:
    work = _workdir(tmp)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for lang, body, mark in blocks(page):
        if mark.startswith("skip") or (mark.startswith("slow-only") and not slow):
            continue
        if lang == "python":
            r = subprocess.run(
                [sys.executable, "-c", body], cwd=work, env=env, capture_output=True, text=True, timeout=BLOCK_S
            )
            assert r.returncode == 0, f"{page.name}: python block failed:\n{body}\n{r.stderr[-3000:]}"
            continue
        for cmd in _commands(body):
            run = cmd if slow else _shortened(cmd, work, slow=mark == "slow")
            r = subprocess.run(run, shell=True, cwd=work, env=env, capture_output=True, text=True, timeout=BLOCK_S)
            assert r.returncode in (0, 1), f"{page.name}: `{cmd}` exited {r.returncode}:\n{r.stderr[-3000:]}"


RUNNABLE = [p for p in PAGES if blocks(p)]


@pytest.mark.parametrize("page", RUNNABLE, ids=[str(p.relative_to(ROOT)) for p in RUNNABLE])
def test_the_pages_examples_run(tmp_path, page):
    _run_page(page, tmp_path, slow=False)


@pytest.mark.slow
@pytest.mark.parametrize("page", RUNNABLE, ids=[str(p.relative_to(ROOT)) for p in RUNNABLE])
def test_the_pages_examples_run_in_full(tmp_path, page):
    _run_page(page, tmp_path, slow=True)


def test_every_report_example_names_a_directory_its_page_makes():
    """A static check the default set can make for every page: `cosim report DIR` and `cosim compare` only
    read directories that an earlier command of the same page writes (`--out DIR`)."""
    for page in PAGES:
        made: set[str] = set()
        for lang, body, mark in blocks(page):
            if lang != "bash" or mark.startswith("skip"):
                continue  # (a slow-only block's directories count: the slow set makes them)
            for cmd in _commands(body):
                parts = shlex.split(cmd)
                if "--out" in parts:
                    made.add(parts[parts.index("--out") + 1].rstrip("/"))
                if parts[:2] in (["cosim", "report"], ["cosim", "compare"]):
                    for p in parts[2:]:
                        if p.startswith("-"):
                            break
                        assert p.rstrip("/") in made, f"{page.name}: `{cmd}` reads {p}, which no earlier command makes"


def _gen():
    spec = importlib.util.spec_from_file_location("gen_pages", ROOT / "docs" / "gen_pages.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_generated_reference_pages_match_the_code():
    gen = _gen()
    for path, text in gen.pages().items():
        assert path.is_file() and path.read_text() == text, f"{path} is stale: run python docs/gen_pages.py"


def test_the_scenario_reference_lists_every_key():
    """The generated reference cannot lose a key: every key of a resolved bundled scenario is in it."""
    import cosim

    text = (ROOT / "docs" / "reference" / "scenario.md").read_text()

    def keys(d, prefix=""):
        for k, v in d.items():
            yield f"{prefix}{k}"
            if isinstance(v, dict) and k not in ("parameters", "variables", "initial", "scale"):
                yield from keys(v, f"{prefix}{k}.")

    for name in ("mpc_ukf_switched_12bit", "lti_switched_12bit"):
        resolved = cosim.load_scenario(ROOT / "scenarios" / f"{name}.yaml").resolved()
        for k in keys(resolved):
            if k.startswith("specs"):
                continue
            assert f"`{k}`" in text, k


def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    r = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr[-4000:]
    assert (tmp_path / "site" / "index.html").is_file()
    html = (tmp_path / "site" / "index.html").read_text()
    assert "fonts.googleapis" not in html and "cdn." not in html  # offline: nothing from outside
    api = (tmp_path / "site" / "reference" / "api" / "index.html").read_text()
    raw = RAW_MARKUP.findall(api)
    assert not raw, f"raw docstring markup on the API page: {raw[:5]}"
    assert api.count('class="autorefs autorefs-internal"') >= 10  # the roles became links


RAW_MARKUP = re.compile(
    r":(?:class|func|meth|attr|mod|data|exc|obj):(?:<code>|`)|doctest: *\+|<blockquote>\s*<blockquote>"
)


def test_the_raw_markup_check_finds_what_it_looks_for():
    for bad in (":class:<code>Run</code>", ":func:`run`", "x  # doctest: +SKIP", "<blockquote>\n<blockquote>"):
        assert RAW_MARKUP.search(bad), bad
    assert not RAW_MARKUP.search('<a class="autorefs" href="#cosim.api.run"><code>run()</code></a>')


# -- user-facing text says what the product does, not how it was made ------------------------------------------
FORBIDDEN = [
    (re.compile(r"\bissues? #?\d+\b", re.I), "an issue number"),
    (re.compile(r"(?<![0-9a-f])[0-9a-f]{7,40}(?![0-9a-f])"), "a commit hash"),
    (re.compile(r"MODEL\.md|DESIGN\.md|shared/"), "a file outside the repository"),
    (re.compile(r"this machine|kept for the record|\btrial \d+, rounded", re.I), "the lab notebook"),
]


def _user_facing() -> list[Path]:
    files = [ROOT / "README.md", *(ROOT / "docs").rglob("*.md"), *(ROOT / "scenarios").glob("*.yaml")]
    for pkg in ("cosim", "controller", "fmu_plant"):
        files += [p for p in (ROOT / pkg).rglob("*") if p.suffix in (".py", ".c", ".h")]
    files += [p for p in (ROOT / "tests").rglob("*.py") if p.name != "test_docs.py"]
    files += list((ROOT / "tests").rglob("README.md"))
    return files


def _hash_like(text: str, m: re.Match) -> bool:
    """Digits and letters mixed, and not a number's mantissa (9.587380e-05) or a word."""
    word = m.group(0)
    letters = {c for c in word if c.isalpha()}
    after = text[m.end() : m.end() + 1]
    before = text[m.start() - 1 : m.start()] if m.start() else ""
    if letters <= {"e"} or before in (".", "-") or after in ("-", "+"):
        return False
    return any(c.isdigit() for c in word) and bool(letters)


def test_no_issue_numbers_hashes_or_outside_files_in_user_facing_text():
    found = []
    for f in _user_facing():
        for i, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            for rx, what in FORBIDDEN:
                for m in rx.finditer(line):
                    if what == "a commit hash" and (not _hash_like(line, m) or "sha256" in line or "GUID" in line):
                        continue
                    found.append(f"{f.relative_to(ROOT)}:{i}: {what}: {m.group(0)!r}")
    assert not found, "\n".join(found[:40]) + (f"\n... {len(found) - 40} more" if len(found) > 40 else "")


def test_the_text_check_itself_finds_what_it_looks_for():
    bad = "fixed in issue 11 at a3f9c21, see MODEL.md, measured on this machine"
    hits = [what for rx, what in FORBIDDEN for m in rx.finditer(bad) if what != "a commit hash" or _hash_like(bad, m)]
    assert set(hits) == {"an issue number", "a commit hash", "a file outside the repository", "the lab notebook"}
