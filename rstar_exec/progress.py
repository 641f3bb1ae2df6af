"""The one progress display of the command line (``rstar uplink`` and ``rstar vv run``).

The caller hands it the current state as one line of text, as often as it likes (the
executive does after every primitive and at every command start); the display decides
what reaches the stream:

- on a terminal, one line rewritten in place (carriage return, erase line), at most
  ``refresh_s`` apart and cut to the terminal's width so it never wraps;
- anywhere else (a log file, a pipe, CI), plain lines without carriage returns: the first
  update at once, then the latest one at most every ``every_s`` seconds, and the last one
  when the display is closed, so a long traverse shows that it is alive and a short sol
  prints two lines rather than one per command.

It writes to stderr by default, so the results on stdout stay clean for scripts.
"""

from __future__ import annotations

import shutil
import sys
import time
from collections.abc import Callable
from typing import TextIO


class LineProgress:
    """A progress line for a terminal, or periodic plain lines off one.

    Args:
        stream: where to write (default: stderr at the time of the call).
        tty: force terminal behaviour on or off (default: ask the stream).
        every_s: off a terminal, the least time between two printed lines.
        refresh_s: on a terminal, the least time between two redraws.
        clock: a monotonic clock in seconds (tests pass their own).
    """

    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        tty: bool | None = None,
        every_s: float = 5.0,
        refresh_s: float = 0.1,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._stream = stream if stream is not None else sys.stderr
        self.tty = bool(self._stream.isatty()) if tty is None else tty
        self._every = every_s if not self.tty else refresh_s
        self._clock = clock
        self._shown_at: float | None = None
        self._shown = ""
        self._latest = ""
        self._drawn = False

    def __call__(self, text: str) -> None:
        """Take the current state; show it now or when the interval is up."""
        self._latest = text
        now = self._clock()
        if self._shown_at is None or now - self._shown_at >= self._every:
            self._show(text)
            self._shown_at = now

    def close(self) -> None:
        """Show the last state (if not shown yet) and end the line on a terminal."""
        if self._latest and self._latest != self._shown:
            self._show(self._latest)
        if self.tty and self._drawn:
            self._stream.write("\n")
            self._stream.flush()
        self._drawn = False

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _show(self, text: str) -> None:
        self._shown = text
        if self.tty:
            width = shutil.get_terminal_size((100, 24)).columns
            self._stream.write("\r\x1b[2K" + text[: max(width - 1, 10)])
            self._drawn = True
        else:
            self._stream.write(text + "\n")
        self._stream.flush()
