"""The shared command-line toolkit of ``frictionfmu`` (argument types, JSON, figures, progress).

Every subcommand of the console script, ``contact``'s and the ones other
packages add, is written against this module:

* :func:`make_parser` builds the top-level parser from *registrars*, callables
  ``register(subparsers)`` that add subcommands; :func:`run_main` parses,
  runs the chosen handler and turns its result into output and an exit code.
* A registrar adds parsers with ``subparsers.add_parser(...)`` and for each
  calls ``parser.set_defaults(handler=fn)``, ``fn(args) -> dict`` returning
  the JSON payload; :func:`add_json_flag` adds the standard ``--json`` flag,
  and ``set_defaults(format_text=g)`` with ``g(payload) -> str`` overrides the
  default human-readable rendering (:func:`format_text`).
* Argument types: :func:`parse_real` (any float literal), :func:`parse_int` (a count of at
  most 18 digits), :func:`plot_path`
  (a figure file name with a known extension); :func:`save_figure` writes a
  matplotlib figure.
* :class:`Progress` (from :mod:`contact.progress`): the one progress display (a live bar on a
  terminal, plain lines otherwise).

Output contract (:func:`run_main`)
----------------------------------
With ``--json`` exactly one JSON object is printed on stdout (non-finite
numbers as ``null``, see :func:`to_jsonable`) and nothing else there.
Exit codes: 0 success; 1 a computation did not converge (the payload has
``"success": False``; it is still printed; a handler that raises
``RuntimeError`` gives the payload ``{"success": false, "message": ...}``); 2 invalid input (a
:class:`~contact.FrictionInputError`, an argparse error, or an ``OSError`` of a
file the user named: missing, read-only or full folder), reported on
stderr as ``<prog>: error: <message>`` and, with ``--json``, also as
``{"error": "<message>"}`` on stdout.
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import errno
import json
import math
import os
import re
import secrets
import sys
from pathlib import Path
from typing import IO, Any, Callable, Iterable, Iterator, Sequence, Union

import numpy as np

from .validation import FrictionInputError
from .progress import Progress

__all__ = [
    "CLIParser",
    "atomic_write",
    "LOCK_OFFSET",
    "try_lock",
    "Progress",
    "UsageError",
    "PLOT_FORMATS",
    "add_json_flag",
    "check_plot_path",
    "dumps",
    "format_text",
    "make_parser",
    "parse_int",
    "parse_real",
    "plot_path",
    "run_main",
    "save_figure",
    "to_jsonable",
]

Registrar = Callable[[Any], None]


# ------------------------------------------------------------------ parsing
class UsageError(Exception):
    """An argparse error, raised instead of exiting so that ``--json`` can report it."""


#: Token of a negative number (a value, not an option), as argparse recognises it.
_NEGATIVE_NUMBER = re.compile(r"^-\d+$|^-\d*\.\d+$")


class CLIParser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors raise :class:`UsageError` (message includes the usage).

    An option nobody knows is reported by the parser of the subcommand it was given to, with
    that subcommand's usage and the closest of its options (``cosim --normal-lod 5``:
    "unrecognized arguments: --normal-lod 5 (did you mean --normal-load?)"), also when the
    subcommand then misses a required argument; a mistyped subcommand gets the closest one.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._argv: list = []          # the arguments this parser was last given
        self.subcommands: Any = None   # the subparsers action (:func:`make_parser`)

    def error(self, message: str):  # noqa: D401 - argparse API
        choice = re.match(r"argument COMMAND: invalid choice: '(.*?)'", message)
        if choice and self.subcommands is not None:
            message += _did_you_mean([(choice.group(1), difflib.get_close_matches(
                choice.group(1), list(self.subcommands.choices), n=1))])
        if self.subcommands is None and not message.startswith("unrecognized arguments"):
            unknown = self.unknown_options(self._argv)   # reported with the error that stopped the parse
            if unknown:
                message = f"{self.unrecognized(unknown)}; {message}"
        raise UsageError(f"{self.format_usage()}{self.prog}: error: {message}")

    def parse_known_args(self, args=None, namespace=None):  # noqa: D102 - argparse API
        self._argv = [str(a) for a in (sys.argv[1:] if args is None else args)]
        return super().parse_known_args(args, namespace)

    def parse_args(self, args=None, namespace=None):  # noqa: D102 - argparse API
        ns, extras = self.parse_known_args(args, namespace)
        if extras:
            sub = None
            if self.subcommands is not None:
                sub = self.subcommands.choices.get(getattr(ns, self.subcommands.dest, None))
            target = sub if isinstance(sub, CLIParser) else self
            target.error(target.unrecognized(extras))
        return ns

    def unknown_options(self, tokens: Sequence[str]) -> list:
        """The tokens before ``--`` that look like options this parser does not know (not a
        negative number, not an option or the unique prefix of one, ``--name=value`` by its name)."""
        known = list(self._option_string_actions)
        unknown = []
        for tok in tokens:
            if tok == "--":
                break
            if len(tok) < 2 or tok[0] not in self.prefix_chars or " " in tok or _NEGATIVE_NUMBER.match(tok):
                continue
            name = tok.split("=", 1)[0]
            if name in known or (name.startswith("--") and any(o.startswith(name) for o in known)):
                continue
            if not name.startswith("--") and any(tok.startswith(o) for o in known if len(o) == 2):
                continue           # a short option with its value attached, "-n3"
            unknown.append(tok)
        return unknown

    def unrecognized(self, extras: Sequence[str]) -> str:
        """argparse's "unrecognized arguments: ..." plus the closest option of this parser."""
        options = [o for o in self._option_string_actions if o.startswith("--")]
        pairs = [(tok.split("=", 1)[0], difflib.get_close_matches(tok.split("=", 1)[0], options, n=1))
                 for tok in self.unknown_options(extras)]
        return f"unrecognized arguments: {' '.join(extras)}" + _did_you_mean(pairs)


def _did_you_mean(pairs: Sequence[tuple]) -> str:
    """`` (did you mean X?)`` for ``(given, [closest])`` pairs with a match ("" for none)."""
    hits = [(given, m[0]) for given, m in pairs if m]
    if not hits:
        return ""
    if len(hits) == 1:
        return f" (did you mean {hits[0][1]}?)"
    return " (did you mean " + ", ".join(f"{m} for {g}" for g, m in hits) + "?)"


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add the standard ``--json`` flag to a subcommand parser."""
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object on stdout (NaN as null) and nothing else")


def parse_real(text: str) -> float:
    """argparse type: any float literal.

    ``nan`` and ``inf`` pass; the library rejects them later with a message
    naming the parameter.  Anything else raises
    ``argparse.ArgumentTypeError("invalid number: '<text>'")``.
    """
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None


#: Most digits :func:`parse_int` takes (every count of the CLI is far below 10**18; a longer one
#: would only overflow where the count meets a float).
INT_DIGITS = 18


def parse_int(text: str) -> int:
    """argparse type of a count (``--samples``, ``--max-periods``, ...): an integer literal of at
    most :data:`INT_DIGITS` digits.

    The range of each count is the library's to check (with a message naming it); this only
    keeps numbers such as a 400-digit ``--max-periods`` (an ``OverflowError`` where the count met
    a float) out.  Raises ``argparse.ArgumentTypeError("invalid integer: ...")``.
    """
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid integer: {text[:40]!r}") from None
    if abs(value) >= 10 ** INT_DIGITS:
        digits = len(str(abs(value)))
        raise argparse.ArgumentTypeError(
            f"invalid integer: {text.strip()[:12]}... ({digits} digits; at most {INT_DIGITS})")
    return value


#: File name extensions ``--plot`` accepts (formats of matplotlib's Agg canvas); the
#: format is taken from the extension, so the file written is exactly the one named.
PLOT_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp", "pgf")


def check_plot_path(text: str, option: str = "--plot") -> str:
    """Return ``text`` if it names a figure file matplotlib can write, else raise.

    The name must be non-empty, must not be an existing directory, must be
    in an existing folder and must end in one of :data:`PLOT_FORMATS`
    (case-insensitive): without an
    extension matplotlib would append ``.png`` (``--plot .`` wrote ``.png``)
    and an unknown one fails only after the computation.

    Raises
    ------
    FrictionInputError
        "`--plot` must ..." naming ``option``.
    """
    if not isinstance(text, str) or not text:
        raise FrictionInputError(f"`{option}` must be a non-empty file name, got {text!r}")
    if os.path.isdir(text):
        raise FrictionInputError(f"`{option}` must be a file name, not the directory {text!r}")
    ext = os.path.splitext(os.path.basename(text))[1][1:].lower()
    if ext not in PLOT_FORMATS:
        raise FrictionInputError(f"`{option}` must end in one of .{', .'.join(PLOT_FORMATS)} "
                                 f"(the figure format), got {text!r}")
    folder = os.path.dirname(text)
    if folder and not os.path.isdir(folder):
        raise FrictionInputError(f"`{option}` must be in an existing folder, got {text!r}")
    return text


def plot_path(text: str) -> str:
    """argparse type of ``--plot FILE``: a figure file name (see :func:`check_plot_path`).

    Raises ``argparse.ArgumentTypeError`` (argparse then names the option:
    ``argument --plot: ...``, exit 2).
    """
    if not text:
        raise argparse.ArgumentTypeError("the plot file name must not be empty")
    try:
        return check_plot_path(text)
    except FrictionInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def make_parser(prog: str, description: str, registrars: Iterable[Registrar] = (),
                *, distribution: str = "frictionfmu") -> CLIParser:
    """Top-level parser with ``--version`` and the subcommands of every registrar.

    Parameters
    ----------
    prog : str
        Program name (error messages start with it).
    description : str
        ``--help`` text.
    registrars : iterable of callables
        Each is called once with the subparsers object, in order.
    distribution : str
        Installed distribution whose version ``--version`` prints.
    """
    parser = CLIParser(prog=prog, description=description)
    try:
        from importlib.metadata import version
        ver = version(distribution)
    except Exception:
        ver = "unknown"
    parser.add_argument("--version", action="version", version=f"%(prog)s {ver}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=CLIParser)
    sub.required = True
    parser.subcommands = sub
    for register in registrars:
        register(sub)
    return parser


# ------------------------------------------------------------------- output
def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and non-finite floats for :func:`json.dumps`.

    Dict keys become strings, tuples/lists/arrays lists, numpy scalars Python
    scalars; non-finite floats (NaN, +-inf) become ``None`` (JSON ``null``);
    any other object its ``str``.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    return str(obj)


def dumps(payload: dict) -> str:
    """The strict JSON text of ``payload`` (via :func:`to_jsonable`; no NaN literals)."""
    return json.dumps(to_jsonable(payload), allow_nan=False)


def format_text(payload: dict) -> str:
    """Default human-readable rendering: one ``key: value`` line per payload entry."""
    lines = []
    for key, val in payload.items():
        val = to_jsonable(val)
        if isinstance(val, float):
            val = f"{val:.10g}"
        elif isinstance(val, list):
            val = ", ".join(f"{v:.10g}" if isinstance(v, float) else str(v) for v in val) or "-"
        lines.append(f"{key:>16}: {val}")
    return "\n".join(lines)



@contextlib.contextmanager
def atomic_write(path: Union[str, Path], mode: str = "w", **open_kw: Any) -> Iterator[IO]:
    """Open ``path`` for writing, atomically: ``with atomic_write(p) as fh: fh.write(...)``.

    The block writes into ``.<name>.<pid>.<random>.part`` in the folder of
    ``path`` (``O_EXCL``, mode ``0o666`` under the umask); when it ends without
    an exception the data is flushed to disk and moved onto ``path``
    (:func:`os.replace`).  Otherwise the temporary file is removed, ``path``
    keeps its old content, and the exception propagates.  ``mode``: ``"w"``
    or ``"wb"``; ``open_kw`` go to :func:`os.fdopen`.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.part")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, mode, **open_kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())  # a full disk is reported here, not after the rename
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def try_lock(fd: int) -> bool:
    """Take an exclusive, non-blocking lock on the open file ``fd``: ``False`` if another open
    file holds it.  POSIX: ``flock`` (released by the kernel when the file is closed or the
    process dies: a crash leaves no stale lock); Windows: ``msvcrt.locking`` of one byte far
    beyond any file's end (:data:`LOCK_OFFSET`: data written below it is never locked).  A file
    system without locks (``ENOLCK``, ``EOPNOTSUPP``) is used unlocked."""
    try:
        if os.name == "nt":  # pragma: no cover - Windows
            import msvcrt
            os.lseek(fd, LOCK_OFFSET, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        else:
            import fcntl
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES, errno.EDEADLK):
            return False
        if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EINVAL):
            raise
    return True


#: Where :func:`try_lock`'s Windows lock byte sits [bytes from the start of the file].
LOCK_OFFSET = 2**62


def save_figure(fig, path: str, *, option: str = "--plot", dpi: int = 120) -> str:
    """Write a matplotlib figure to ``path`` atomically and close it; return ``path``.

    The format is the one of the extension (:func:`check_plot_path`), passed
    to matplotlib explicitly, so the file written is exactly ``path`` (the
    returned name, which the subcommands report as ``"file"``).  The figure
    is written to a temporary file in the same folder and moved onto ``path``
    with :func:`os.replace`: a full disk or a failing writer leaves neither a
    truncated ``path`` nor the temporary file behind (an existing ``path`` is
    kept as it was).

    Raises
    ------
    FrictionInputError
        "`--plot` could not be written: ..." if the file cannot be written
        (missing, read-only or full folder; a format this installation cannot
        write, such as ``.pgf`` without a TeX system), and the errors of
        :func:`check_plot_path` (checked first).
    """
    import matplotlib.pyplot as plt  # lazy: matplotlib only when a figure is saved
    try:
        check_plot_path(path, option)
        ext = os.path.splitext(os.path.basename(path))[1][1:].lower()
        with atomic_write(path, "wb") as fh:
            fig.savefig(fh, format=ext, dpi=dpi, bbox_inches="tight")
    except FrictionInputError:
        raise
    except (OSError, ValueError, RuntimeError) as exc:
        # ValueError: a format this matplotlib cannot write; RuntimeError: a missing helper
        # program (pgf needs a TeX system)
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise FrictionInputError(f"`{option}` could not be written to {path!r}: {why}") from None
    finally:
        plt.close(fig)
    return path


# --------------------------------------------------------------------- main
def _error(prog: str, message: str, want_json: bool, usage: str | None = None) -> int:
    if usage is not None:
        sys.stderr.write(usage if usage.endswith("\n") else usage + "\n")
    else:
        sys.stderr.write(f"{prog}: error: {message}\n")
    if want_json:
        sys.stdout.write(json.dumps({"error": message}) + "\n")
    return 2


def _quiet_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's final flush of a closed pipe
    raises no second ``BrokenPipeError`` (the recipe of Python's ``signal`` documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):   # stdout is not a file (a test's capture)
        pass


def run_main(parser: argparse.ArgumentParser, argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the handler, print; return the exit code.

    See the module docstring for the output contract and exit codes.
    ``parser`` is normally made by :func:`make_parser` (a :class:`CLIParser`).
    """
    prog = parser.prog
    argv = list(sys.argv[1:] if argv is None else argv)
    want_json = "--json" in argv
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        text = str(exc)
        return _error(prog, text.rsplit(": error: ", 1)[-1], want_json, usage=text)
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    want_json = bool(getattr(args, "json", False))
    try:
        payload = args.handler(args)
    except FrictionInputError as exc:
        return _error(prog, str(exc), want_json)
    except OSError as exc:  # a file the user named cannot be read or written (read-only, full disk)
        return _error(prog, f"a file could not be read or written: {exc}", want_json)
    except MemoryError as exc:  # sizes the library does not bound asked for more than the machine has
        return _error(prog, f"the arguments ask for more memory than is available ({exc}): "
                      "use smaller sizes", want_json)
    except RuntimeError as exc:  # a solver that did not converge: exit 1, never a traceback
        payload = {"success": False, "message": f"{type(exc).__name__}: {exc}"}
        args.format_text = None  # the subcommand's own rendering expects its full payload
    try:
        if want_json:
            sys.stdout.write(dumps(payload) + "\n")
        else:
            fmt = getattr(args, "format_text", None) or format_text
            print(fmt(payload))
        sys.stdout.flush()
    except BrokenPipeError:  # the reader left (``frictionfmu ... | head -1``): no traceback
        _quiet_stdout()
    if payload.get("success", True) is False:
        sys.stderr.write(f"{prog}: warning: {payload.get('message', 'computation did not converge')}\n")
        return 1
    return 0
