"""Every code block of the README runs: ``pycon`` blocks as doctests (their output checked), ``python``
blocks executed; the ``bash`` quick start is the CI's own command and not re-run here."""

import doctest
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```(pycon|python)\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_an_api_example_with_its_output():
    kinds = [k for k, _ in BLOCKS]
    assert "pycon" in kinds and "python" in kinds


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_block(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write results/ here
    kind, code = BLOCKS[index]
    if kind == "python":
        exec(compile(code, f"README block {index}", "exec"), {})
        return
    test = doctest.DocTestParser().get_doctest(code, {}, f"README block {index}", str(README), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0, f"README block {index}: {runner.failures} of {runner.tries} examples differ"
