"""Every code block of the README and of docs/ runs: ``pycon`` blocks as doctests (their output checked), ``python``
blocks executed; the ``bash`` quick start is the CI's own command and not re-run here."""

import doctest
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: the README and every docs page: (file, kind, code) of each pycon or python block
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
BLOCKS = [(page, kind, code) for page in PAGES
          for kind, code in re.findall(r"```(pycon|python)\n(.*?)```", page.read_text(), flags=re.S)]


def test_the_readme_has_an_api_example_with_its_output():
    kinds = [k for page, k, _ in BLOCKS if page == README]
    assert "pycon" in kinds and "python" in kinds


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_block(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write results/ here
    page, kind, code = BLOCKS[index]
    name = f"{page.relative_to(ROOT)} block {index}"
    if kind == "python":
        exec(compile(code, name, "exec"), {})
        return
    test = doctest.DocTestParser().get_doctest(code, {}, name, str(page), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0, f"{name}: {runner.failures} of {runner.tries} examples differ"


def test_the_readme_is_short_and_its_links_resolve():
    """The README a user reads: at most 250 lines, and every relative link and image in it and in docs/ exists."""
    assert len(README.read_text().splitlines()) <= 250
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: {target}"
