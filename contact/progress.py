"""The one progress display of the command line: :class:`Progress` (re-exported by
:mod:`contact.cli_common`).

A live bar on a terminal, plain rate-limited lines otherwise, always on stderr (``--json`` keeps
stdout to its one object).  The library never writes to stderr: long work takes ``progress=``
callbacks, and the CLI passes a :class:`Progress`.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any, Callable, TextIO

__all__ = ["Progress"]


class Progress:
    """The one progress display of the CLI: ``bar(done, total)``, then ``bar.close()``.

    Shows ``label``, ``done/total`` and the elapsed time on ``stream`` (default ``sys.stderr``):

    * on a terminal, a live bar ``label [#######.....] done/total  elapsed s`` redrawn in place
      (``\\r``) on every call, its line ended when ``done >= total`` or at :meth:`close`;
    * otherwise (a pipe, a log file, a CI job) plain lines, rate-limited: one when the bar
      starts (or its label changes), then at most one per ``step`` of the total (10 %) and one
      every ``interval`` seconds (10 s) while it runs, and one when it ends::

          validation sweep: started
          validation sweep: 59/585 (10 %), 12.3 s
          validation sweep: 585/585 done, 96.0 s

    ``--json`` does not silence it: progress goes to stderr and stdout keeps its one JSON object
    (only a bar drawn on ``sys.stdout`` itself is silent with ``json``).  A ``total <= 0`` means
    "not known yet" (a stage that has just started).  Also a context manager.

    Parameters
    ----------
    label : str
        Text in front of the bar.
    json : bool
        ``--json`` was given: silent if ``stream`` is ``sys.stdout`` (whose one line is the JSON).
    stream : text stream, optional
        Where to draw; default ``sys.stderr`` (looked up when the bar is made).
    enabled : bool, optional
        Force drawing on or off (default: on, except as said for ``json``).
    width : int
        Number of bar cells.
    label_width : int
        Left-justify the label to this width (aligns successive bars).
    live : bool, optional
        Redraw a bar in place (default: ``stream.isatty()``) or write plain lines.
    interval : float
        Plain lines: seconds between two lines while the total is not reached [s].
    step : float
        Plain lines: a line each time ``done/total`` passes a multiple of ``step`` [1].
    clock : callable
        The clock [s] (default :func:`time.perf_counter`; tests pass a fake one).

    Examples
    --------
    >>> import io
    >>> log = io.StringIO()                      # not a terminal: plain lines
    >>> bar = Progress("sweep", stream=log, clock=lambda: 0.0)
    >>> for i in range(3):
    ...     bar(i + 1, 3)
    >>> bar.close()
    >>> print(log.getvalue().strip())
    sweep: 1/3 (33 %), 0.0 s
    sweep: 2/3 (67 %), 0.0 s
    sweep: 3/3 done, 0.0 s
    """

    def __init__(self, label: str = "", *, json: bool = False, stream: TextIO | None = None,
                 enabled: bool | None = None, width: int = 28, label_width: int = 0,
                 live: bool | None = None, interval: float = 10.0, step: float = 0.1,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            enabled = not (json and self.stream is sys.stdout)
        self.enabled = bool(enabled)
        if live is None:
            isatty = getattr(self.stream, "isatty", None)
            try:
                live = bool(isatty and isatty())
            except (OSError, ValueError):     # a closed stream
                live = False
        self.live = bool(live)
        self.label = label
        self.width = int(width)
        self.label_width = int(label_width)
        self.interval = float(interval)
        self.step = float(step)
        self.clock = clock
        self.t0 = clock()
        self._open = False          # a live line is drawn and not yet ended
        self._last_t = None         # plain lines: time of the last line (None: none yet)
        self._last_bucket = -1      # plain lines: done/total // step at the last line
        self._ended = False         # plain lines: the end line is written

    @classmethod
    def for_args(cls, args: argparse.Namespace, label: str = "", **kw) -> "Progress":
        """The bar of a subcommand (``args.json``: see ``json``)."""
        return cls(label, json=bool(getattr(args, "json", False)), **kw)

    def elapsed(self) -> float:
        """Seconds since the bar was made [s]."""
        return self.clock() - self.t0

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()

    def __call__(self, done: int, total: int, label: str | None = None, *_ignored: Any) -> None:
        """Show ``done`` of ``total``; a ``str`` ``label`` replaces the label.

        Further positional arguments (e.g. the row that ``run_sweep`` passes)
        are ignored, and so is a non-``str`` third argument.
        """
        if isinstance(label, str) and label != self.label:
            self.label = label
            self._last_t, self._last_bucket, self._ended = None, -1, False   # a new line starts
        if not self.enabled:
            return
        if self.live:
            self._draw_live(done, total)
        else:
            self._line(done, total)

    def _draw_live(self, done: int, total: int) -> None:
        w = self.width
        known = total > 0
        k = min(max(int(w * done / total) if known else 0, 0), w)
        self._write(f"\r{self.label:<{self.label_width}} [{'#' * k}{'.' * (w - k)}] "
                    f"{done}/{total if known else '?'} {self.elapsed():6.1f}s")
        self._open = not known or done < total
        if not self._open:
            self._write("\n")

    def _line(self, done: int, total: int) -> None:
        now, el = self.clock(), self.elapsed()
        head = f"{self.label}: " if self.label else ""
        if total <= 0:
            if self._last_t is None:
                self._last_t = now
                self._write(f"{head}started\n")
            return
        if done >= total:
            if not self._ended:
                self._ended = True
                self._last_t = now
                self._write(f"{head}{done}/{total} done, {el:.1f} s\n")
            return
        self._ended = False
        bucket = int(done / total / self.step) if self.step > 0 else 0
        due = (self._last_t is None or now - self._last_t >= self.interval
               or bucket > self._last_bucket)
        if due:
            self._last_t, self._last_bucket = now, bucket
            self._write(f"{head}{done}/{total} ({100.0 * done / total:.0f} %), {el:.1f} s\n")

    def status(self, text: str) -> None:
        """Show a free-form status ``label: text, elapsed s`` (no total known): redrawn in place
        on a terminal, else a line at the first call and then every ``interval`` seconds."""
        if not self.enabled:
            return
        head = f"{self.label}: " if self.label else ""
        if self.live:
            self._write(f"\r{head}{text}, {self.elapsed():5.1f}s")
            self._open = True
            return
        now = self.clock()
        if self._last_t is None or now - self._last_t >= self.interval:
            self._last_t = now
            self._write(f"{head}{text}, {self.elapsed():.1f} s\n")

    def note(self, text: str) -> None:
        """One line of text (``label: text``) now, whatever the rate limit (e.g. what a long
        first step is doing); ends an open live line first."""
        if not self.enabled:
            return
        self.close()
        head = f"{self.label}: " if self.label else ""
        self._write(f"{head}{text}\n")

    def close(self) -> None:
        """End the line if one is drawn (idempotent)."""
        if self._open:
            self._write("\n")
            self._open = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
