"""Open a ``report.html`` in a real browser (Debian's headless Chromium) and check it as a reader would see it:
no console message or script error, no request (the page is self-contained), every figure decoded (natural size
> 0), and the key numbers on the page equal to the JSON's; a screenshot is kept in ``results/test-artifacts``."""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: the flags of a headless Chromium on a closed network (no background connections, no sandbox as root)
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars")
ARTIFACTS = Path(__file__).resolve().parents[1] / "results" / "test-artifacts"


def _chromium(*args: str) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True,
                              text=True, timeout=180)


def check_report(path: Path, expected: dict[str, Any], shot: str) -> dict[str, str]:
    """Check ``path`` in Chromium; ``expected``: key number -> its JSON value. Returns every key on the page."""
    if CHROMIUM is None:
        pytest.skip("Debian's chromium is not installed here (.ci/run installs it with apt-get where it can)")
    text = path.read_text()
    assert not re.search(r'(?:src|href)="(?!data:|#)', text), "the page refers to something outside itself"
    run = _chromium("--enable-logging=stderr", "--v=0", "--virtual-time-budget=8000", "--dump-dom", path.as_uri())
    assert run.returncode == 0, run.stderr[-2000:]
    body = re.search(r"<body([^>]*)>", run.stdout)
    assert body is not None, run.stdout[:500]
    attrs = dict(re.findall(r'([a-z-]+)="([^"]*)"', body.group(1)))
    figures = len(list(path.parent.glob("*.png")))
    assert attrs.get("data-figures-loaded") == f"{figures}/{figures}", attrs
    assert attrs.get("data-errors") == "0" and attrs.get("data-resources") == "0", attrs
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line]
    assert console == [], console
    keys = {html.unescape(k): html.unescape(v)
            for k, v in re.findall(r'data-key="([^"]+)" data-value="([^"]*)"', run.stdout)}
    for name, value in expected.items():
        assert name in keys, (name, sorted(keys))
        shown = keys[name]
        assert (json.loads(shown) if not isinstance(value, str) else shown) == value, (name, shown, value)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    target = ARTIFACTS / f"report_{shot}.png"
    snap = _chromium(f"--screenshot={target}", "--window-size=1200,2400", path.as_uri())
    assert snap.returncode == 0 and target.stat().st_size > 10_000, snap.stderr[-1000:]
    return keys
