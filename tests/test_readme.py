"""The README is a short guide whose promises hold: the quick start is exactly the two commands (the second is
the one CI runs), the checks it documents exist, every docs page is linked, and it stays within 250 lines.

The README's code blocks themselves run in tests/test_docs.py, with those of docs/*.md.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")

INSTALL_AND_RUN = "pip install -e . && eqopt sweep --both --out eqopt-out --overwrite"
TEST_COMMAND = 'pip install -e ".[test]" && python -m pytest -q -n 2'


def _section(title: str) -> str:
    m = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", README, flags=re.S | re.M)
    assert m, f"README has no '## {title}' section"
    return m.group(1)


def test_readme_is_a_short_guide():
    assert len(README.splitlines()) <= 250


def test_quick_start_is_exactly_the_two_commands():
    quick = _section("Quick start")
    commands = [ln.strip() for block in re.findall(r"^```bash\n(.*?)^```", quick, flags=re.S | re.M)
                for ln in block.splitlines() if ln.strip() and "venv" not in ln]
    assert commands == [INSTALL_AND_RUN, TEST_COMMAND]


def test_ci_runs_the_readmes_test_command():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "python -m pip install --quiet -e \".[test]\" && python -m pytest -q -n 2" in ci
    # and the slow set (the long reference cases the default run leaves out), after the robustness check
    assert ci.index("bash tests/robustness.sh") < ci.index("python -m pytest -q -m slow -n 2")


def test_documented_checks_exist():
    quick = _section("Quick start")
    assert "python -m pytest -m slow -n 2" in quick
    assert "bash tests/robustness.sh" in quick and (ROOT / "tests" / "robustness.sh").exists()
    robustness = (ROOT / "tests" / "robustness.sh").read_text(encoding="utf-8")
    assert "EQOPT_TEST_PERTURB=1e-10" in robustness and "OPENBLAS_CORETYPE=Haswell" in robustness
    assert "-m slow" in (ROOT / "pyproject.toml").read_text(encoding="utf-8")  # the default run excludes slow
    from test_docs import NOT_RUN, SLOW  # the block markers the README documents are the ones tested
    assert f"`{NOT_RUN} <reason>`" in quick and f"`{SLOW} <reason>`" in quick


def test_every_docs_page_is_linked():
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert f"](docs/{page.name})" in README, f"README does not link docs/{page.name}"


def test_cli_section_says_which_loads_a_parameter_applies():
    # issue 19 section 5: '--param p' without a scene runs on the tent (g - 0.8h - p), not on g - p
    cli = _section("Command line")
    assert "g − 0.8h − p" in cli and "catenary --param p" in cli
    assert "eqopt simulate catenary --param p" in README
