"""Headless Chromium for the report tests (a helper module, not a test file).

:func:`find_chromium` locates a Chromium-family browser; :func:`dump_dom`
loads a page from ``file://`` and returns the DOM serialized after its
scripts ran; :func:`screenshot` renders it to a PNG.  Each run uses a fresh
temporary profile (``--user-data-dir``) and is killed, with its whole process
group, if it exceeds the timeout.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import signal
import subprocess
import tempfile

__all__ = ["find_chromium", "dump_dom", "screenshot", "ChromiumError"]

_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable",
          "headless_shell")
_FALLBACKS = ("/usr/bin/chromium",)
_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
          "--no-first-run", "--no-default-browser-check", "--disable-extensions",
          "--hide-scrollbars", "--virtual-time-budget=5000")


class ChromiumError(RuntimeError):
    """The browser failed, timed out or produced no output."""


def find_chromium() -> str | None:
    """Path of a Chromium-family executable, or ``None``.

    Looks for ``chromium``, ``chromium-browser``, ``google-chrome``,
    ``google-chrome-stable`` and ``headless_shell`` on ``PATH``, then
    ``/usr/bin/chromium``.  The environment variable ``CHROMIUM`` (a path)
    takes precedence when it names an executable file.
    """
    env = os.environ.get("CHROMIUM")
    if env and os.path.isfile(env) and os.access(env, os.X_OK):
        return env
    for name in _NAMES:
        path = shutil.which(name)
        if path:
            return path
    for path in _FALLBACKS:
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None


def _run(args: list[str], timeout: float) -> subprocess.CompletedProcess:
    exe = find_chromium()
    if exe is None:
        raise ChromiumError("no Chromium executable found")
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        cmd = [exe, *_FLAGS, f"--user-data-dir={profile}", *args]
        env = dict(os.environ, HOME=profile)  # keep ~/.config, crash dumps out of the real home
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, env=env, start_new_session=True)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # the launcher script and its children
            proc.communicate()
            raise ChromiumError(f"{exe} timed out after {timeout} s: {' '.join(args)}") from None
        finally:
            if proc.poll() is None:  # pragma: no cover - defensive
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    res = subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    if res.returncode != 0:
        tail = err.decode("utf-8", "replace")[-2000:]
        raise ChromiumError(f"{exe} exited with {res.returncode}: {tail}")
    return res


def dump_dom(html_path: str | os.PathLike, timeout: float = 60) -> str:
    """The DOM of ``html_path`` serialized after its scripts (and load event) ran.

    Runs ``chromium --headless --no-sandbox --disable-gpu --disable-dev-shm-usage
    --virtual-time-budget=5000 --dump-dom file://...`` with a temporary profile.

    Parameters
    ----------
    html_path : path-like
        Local HTML file.
    timeout : float
        Wall-time limit [s]; the browser's process group is killed beyond it.

    Returns
    -------
    str
        The serialized DOM (``document.documentElement.outerHTML``).
    """
    uri = pathlib.Path(html_path).resolve().as_uri()
    res = _run(["--dump-dom", uri], timeout)
    dom = res.stdout.decode("utf-8", "replace")
    if "<html" not in dom.lower():
        raise ChromiumError(f"no DOM in the output of --dump-dom {uri}: {dom[:200]!r}")
    return dom


def screenshot(html_path: str | os.PathLike, png_path: str | os.PathLike, width: int = 1200,
               height: int = 2000, timeout: float = 60) -> pathlib.Path:
    """Render ``html_path`` into the PNG ``png_path`` (``width`` x ``height`` pixels).

    Returns
    -------
    pathlib.Path
        ``png_path``, which exists and is non-empty.
    """
    uri = pathlib.Path(html_path).resolve().as_uri()
    png = pathlib.Path(png_path).resolve()
    png.unlink(missing_ok=True)
    _run([f"--screenshot={png}", f"--window-size={int(width)},{int(height)}", uri], timeout)
    if not png.is_file() or png.stat().st_size == 0:
        raise ChromiumError(f"no screenshot written to {png}")
    return png
