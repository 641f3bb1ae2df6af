"""Self-contained HTML pages: one skeleton and stylesheet, figures people can read.

A page holds everything it shows: the CSS is inline, every image is a ``data:`` URI,
nothing is fetched from the network, so the file can be mailed or archived alone. The
stylesheet follows the V&V report's (sans-serif, ruled tables, green/blue/red verdict
cells) and adds what a 1280 px browser needs: text that wraps inside its cell instead
of running out of it, images scaled to the page width.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Iterable, Sequence

CSS = """
body{font-family:sans-serif;margin:2em auto;max-width:1200px;padding:0 1em;line-height:1.35}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:0.8em 0;max-width:100%}
td,th{border:1px solid #aaa;padding:3px 8px;text-align:left;vertical-align:top;
overflow-wrap:anywhere}
th{background:#eee}td.num{text-align:right;white-space:nowrap}
.holds,.completed,.ok{background:#c8f0c8}.demonstrated,.stopped{background:#c8e0f8}
.violated,.not-demonstrated,.faulted{background:#f8c8c8}
img{max-width:100%;height:auto;display:block;margin:0.5em 0}
p,li{overflow-wrap:anywhere}.caption{font-size:0.9em;color:#333;max-width:60em}
"""


def esc(text: object) -> str:
    """Escape any value for HTML text or a quoted attribute."""
    return html.escape(str(text), quote=True)


def figure(value: float | int | None, unit: str = "", decimals: int = 0) -> str:
    """Format a figure plainly: thousands separators, fixed decimals, a unit; "-" for none.

    >>> figure(23090.456, "J", 1)
    '23,090.5 J'
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    text = f"{value:,.{decimals}f}"
    return f"{text} {unit}".rstrip()


def png_img(alt: str, data: bytes) -> str:
    """Return an ``<img>`` carrying the PNG bytes inline as a data URI."""
    encoded = base64.b64encode(data).decode("ascii")
    return f"<img alt='{esc(alt)}' src='data:image/png;base64,{encoded}'/>"


def table(
    headers: Sequence[str] | None, rows: Iterable[Sequence[str]], numeric: Sequence[int] = ()
) -> str:
    """Return a table of HTML cells (escaped by the caller); ``numeric`` columns align right."""
    head = (
        "" if headers is None else "<tr>" + "".join(f"<th>{esc(h)}</th>" for h in headers) + "</tr>"
    )
    body = "".join(
        "<tr>"
        + "".join(
            f"<td class='num'>{c}</td>" if i in numeric else f"<td>{c}</td>"
            for i, c in enumerate(r)
        )
        + "</tr>"
        for r in rows
    )
    return f"<table>{head}{body}</table>"


def page(title: str, body: str) -> str:
    """Return the whole document: doctype, inline stylesheet, the escaped title, the body."""
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{esc(title)}</title><style>{CSS}</style></head><body>\n{body}\n</body></html>\n"
    )
