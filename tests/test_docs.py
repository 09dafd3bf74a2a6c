"""The documentation's code runs as written: every ```python block of README.md and docs/*.md, each on its
own (self-contained) in a fresh temporary folder with matplotlib on the headless Agg backend.  Functions a
block defines whose names start with ``test_`` (the ``eqopt.testing`` examples) are called too.

Markers, on a block's first line (documented in the README's quick start):

* ``# not run: <reason>`` - the block is shown but not run (the test is skipped with the reason);
* ``# slow: <reason>`` - the block takes more than a few seconds and runs only with ``-m slow``.

Also checked: every ```toml block parses (and a scene file loads with ``Scene.from_toml``), every
``eqopt ...`` command of a bash block names options the CLI has, and every relative link or image of these
pages points at a file that exists.
"""

from __future__ import annotations

import re
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
NOT_RUN = "# not run:"
SLOW = "# slow:"
_FENCE = re.compile(r"^```(\w+)[ \t]*\n(.*?)^```[ \t]*$", flags=re.S | re.M)


@dataclass(frozen=True)
class Block:
    page: Path
    line: int       # the line of the opening fence
    language: str
    code: str

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    @property
    def first_line(self) -> str:
        return self.code.lstrip("\n").split("\n", 1)[0].strip()

    def marker(self, prefix: str) -> str | None:
        """The reason after ``prefix`` when the block's first line carries it, else None."""
        first = self.first_line
        return first[len(prefix):].strip() if first.lower().startswith(prefix) else None


def blocks(language: str) -> list[Block]:
    found = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in _FENCE.finditer(text):
            if m.group(1) == language:
                found.append(Block(page, text.count("\n", 0, m.start()) + 1, language, m.group(2)))
    return found


def _params():
    params = []
    for b in blocks("python"):
        marks = [pytest.mark.slow] if b.marker(SLOW) is not None else []
        params.append(pytest.param(b, id=b.name, marks=marks))
    return params


@pytest.fixture
def headless(tmp_path, monkeypatch):
    """A fresh working folder and matplotlib on Agg; figures a block leaves open are closed afterwards."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    if "matplotlib" in sys.modules:
        import matplotlib
        matplotlib.use("Agg")
    yield tmp_path
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.mark.parametrize("block", _params())
def test_python_block_runs(block: Block, headless):
    reason = block.marker(NOT_RUN)
    if reason is not None:
        pytest.skip(f"{block.name}: not run: {reason}")
    # a module of its own in sys.modules: a block may define a dataclass (a user's load or obstacle kind),
    # which looks its module up there
    import types
    module = types.ModuleType(f"docs_block_{block.line}")
    namespace = module.__dict__
    sys.modules[module.__name__] = module
    try:
        exec(compile(block.code, block.name, "exec", dont_inherit=True), namespace)
        for name, obj in list(namespace.items()):
            if name.startswith("test_") and callable(obj):
                obj()
    except Exception as exc:  # name the block: the traceback alone points into exec'd text
        raise AssertionError(f"python block {block.name} failed: {exc!r}\n{block.code}") from exc


def test_blocks_are_found_and_markers_are_well_formed():
    python = blocks("python")
    assert len([b for b in python if b.page.name == "README.md"]) >= 6   # one per concept
    assert {b.page.name for b in python} >= {"README.md", "theory.md", "sweeps.md"}
    for b in python:
        for prefix in (NOT_RUN, SLOW):
            reason = b.marker(prefix)
            assert reason is None or reason, f"{b.name}: '{prefix}' needs a reason after the colon"
            later = [ln for ln in b.code.split("\n")[1:] if ln.strip().lower().startswith(prefix)]
            assert not later, f"{b.name}: '{prefix}' counts only on the block's first line"


@pytest.mark.parametrize("block", [pytest.param(b, id=b.name) for b in blocks("toml")])
def test_toml_block_parses(block: Block, tmp_path):
    data = tomllib.loads(block.code)
    if "length" in data:  # a scene file
        from eqopt import Scene
        path = tmp_path / "scene.toml"
        path.write_text(block.code, encoding="utf-8")
        scene = Scene.from_toml(path)
        assert scene.length == data["length"]


_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", [pytest.param(p, id=str(p.relative_to(ROOT))) for p in PAGES])
def test_relative_links_point_at_files(page: Path):
    text = _FENCE.sub("", page.read_text(encoding="utf-8"))
    missing = []
    for target in _LINK.findall(text):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue  # a URL or an anchor on the same page
        path = (page.parent / target.split("#", 1)[0]).resolve()
        if not path.exists():
            missing.append(target)
    assert not missing, f"{page.name}: links to missing files: {missing}"


def test_marker_parsing():
    page = ROOT / "README.md"
    assert Block(page, 1, "python", "# not run: needs a cluster\nx = 1\n").marker(NOT_RUN) == "needs a cluster"
    assert Block(page, 1, "python", "# Slow: a 100-point sweep\n").marker(SLOW) == "a 100-point sweep"
    assert Block(page, 1, "python", "x = 1  # not run: late\n").marker(NOT_RUN) is None


def _command_lines():
    lines = []
    for language in ("bash", "sh"):
        for b in blocks(language):
            for k, raw in enumerate(b.code.splitlines()):
                # a command may follow "&&" (the quick start); comments after '#' are prose
                for part in raw.split("#", 1)[0].split("&&"):
                    part = part.strip()
                    if part.startswith("eqopt "):
                        lines.append(pytest.param(part, id=f"{b.name}+{k + 1}"))
    return lines


@pytest.mark.parametrize("line", _command_lines())
def test_documented_commands_use_existing_options(line: str):
    """Every ``eqopt ...`` line shown in a bash block names a sub-command and options that exist."""
    from eqopt.cli import build_parser
    parser = build_parser()
    commands = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices
    tokens = re.sub(r"[\[\]|]", " ", line).split()
    if tokens[1].startswith("--"):   # eqopt --version
        assert tokens[1] in parser._option_string_actions, line
        return
    assert tokens[1] in commands, f"unknown sub-command in {line!r}"
    known = commands[tokens[1]]._option_string_actions
    unknown = [t for t in tokens[2:] if t.startswith("--") and t.split("=", 1)[0] not in known]
    assert not unknown, f"{line!r}: options {unknown} do not exist for 'eqopt {tokens[1]}'"
