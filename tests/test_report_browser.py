"""The uplink and V&V report pages in a real headless browser, 1280 px wide.

Each page is copied with a small script appended that, once the page has loaded,
writes what it measured into the DOM: every image decoded (``naturalWidth > 0``), no
text wider than its box (``scrollWidth <= clientWidth`` for table cells, paragraphs and
headings), no horizontal scrolling of the page. Chromium's ``--dump-dom`` hands the DOM
back. Skips, saying why, where no browser can be had (``.ci/chromium.sh`` installs
Debian's ``chromium``; ``RSTAR_BROWSER`` names another binary).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from outputs_check import SEQ, uplink, vv_smoke

WIDTH = 1280
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

PROBE = """
<script>
window.addEventListener("load", () => {
  const images = [...document.images].map(i => ({alt: i.alt, ok: i.complete,
    w: i.naturalWidth, h: i.naturalHeight, shown: i.getBoundingClientRect().width}));
  const overflow = [];
  for (const el of document.querySelectorAll("td, th, p, h1, h2, h3, li, pre")) {
    if (el.clientWidth > 0 && el.scrollWidth > el.clientWidth + 1) {
      overflow.push({tag: el.tagName, text: el.textContent.slice(0, 80),
        scroll: el.scrollWidth, client: el.clientWidth});
    }
  }
  const out = document.createElement("pre");
  out.id = "rstar-probe";
  out.textContent = JSON.stringify({images, overflow,
    page: document.documentElement.scrollWidth, viewport: window.innerWidth});
  document.body.appendChild(out);
});
</script>
"""


def browser() -> str:
    """Return a headless-capable browser binary, or skip the test saying why."""
    named = os.environ.get("RSTAR_BROWSER")
    names = (named,) if named else CANDIDATES
    found = next((b for b in map(shutil.which, names) if b), None)
    if not found:
        pytest.skip(
            "no headless browser here (looked for chromium, google-chrome; set RSTAR_BROWSER "
            "or run .ci/chromium.sh to install Debian's chromium)"
        )
    return found


def chromium_args(binary: str, profile: Path) -> list[str]:
    """The flags of a quiet, offline, throw-away headless browser."""
    return [
        binary,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        f"--window-size={WIDTH},1000",
    ]


def measure(page: Path, tmp: Path) -> dict:
    """Load ``page`` with the probe appended and return what the probe measured."""
    probed = tmp / f"probed-{page.parent.name}.html"
    text = page.read_text(encoding="utf-8")
    assert "</body>" in text
    probed.write_text(text.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    args = chromium_args(browser(), tmp / "profile")
    try:
        r = subprocess.run(
            [*args, "--virtual-time-budget=5000", "--dump-dom", probed.as_uri()],
            capture_output=True,
            text=True,
            timeout=120,
        )
    except subprocess.TimeoutExpired:
        pytest.skip("the headless browser did not answer within 120 s")
    m = re.search(r'<pre id="rstar-probe">(.*?)</pre>', r.stdout, re.S)
    if r.returncode != 0 and m is None:
        pytest.skip(f"the headless browser could not start: {r.stderr.strip()[-300:]}")
    assert m, f"the probe did not run: {r.stderr[-500:]}"
    return json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&"))


def check(result: dict, images: int) -> None:
    assert len(result["images"]) >= images
    bad = [i for i in result["images"] if not (i["ok"] and i["w"] > 0 and i["h"] > 0)]
    assert not bad, f"images that do not decode: {bad}"
    assert all(0 < i["shown"] <= WIDTH for i in result["images"])
    assert not result["overflow"], f"text wider than its box: {result['overflow'][:5]}"
    assert result["page"] <= result["viewport"] <= WIDTH, "the page scrolls sideways"


def test_uplink_page_renders(tmp_path: Path) -> None:
    browser()
    out = tmp_path / "uplink"
    r = uplink(SEQ / "sol-0003-multimode.yaml", "--scenario", "slip-rope", "--out", out)
    assert r.returncode == 0, r.stderr
    check(measure(out / "report.html", tmp_path), images=1)


def test_vv_page_renders(tmp_path: Path) -> None:
    browser()
    out = tmp_path / "vv"
    r = vv_smoke(out, "--quiet")
    assert r.returncode in (0, 1), r.stderr  # 1: a bound verdict, the page is still written
    check(measure(out / "report.html", tmp_path), images=3)


def test_the_probe_sees_a_broken_image_and_an_overflow(tmp_path: Path) -> None:
    """The check itself can fail: a page with both faults is caught on both counts."""
    browser()
    page = tmp_path / "bad" / "report.html"
    page.parent.mkdir()
    page.write_text(
        "<!DOCTYPE html><html><body><table><tr><td style='width:80px;max-width:80px;"
        "white-space:nowrap;overflow:hidden'>" + "x" * 200 + "</td></tr></table>"
        "<img alt='broken' src='data:image/png;base64,AAAA'/></body></html>"
    )
    result = measure(page, tmp_path)
    assert [i["alt"] for i in result["images"] if i["w"] == 0] == ["broken"]
    assert [o["tag"] for o in result["overflow"]] == ["TD"]
