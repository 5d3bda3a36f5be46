"""Reading what comes from outside without letting it cost more than it may.

ROS-free helpers shared by the map readers (`ehaco_ros.maps`), the parameter file
(`ehaco_ros.settings`), the CLI and the node:

* `read_regular`: only a regular file, opened without blocking (a FIFO or a device
  is refused at once, never read), read up to a size limit;
* `load_yaml`: PyYAML's safe loader with a limit on nesting depth and on the number
  of nodes, and every parser exception as one `InputError` line;
* `short`: a value rendered for an error message, truncated *before* it is formatted
  (a YAML alias bomb expands to a value whose full repr would take gigabytes);
* `clean`: text from outside with its control characters escaped, for a log line or
  a diagnostics message (a newline in a frame id must not forge a log line);
* `frame_id_problem`: why a frame id is not usable (too long, not printable).
"""

from __future__ import annotations

import os
import reprlib
import stat
from pathlib import Path
from typing import BinaryIO

import yaml

from ehaco_ros.core.params import InputError

YAML_MAX_BYTES = 1 << 20  # a map YAML or a parameter file: names and numbers, not data
YAML_MAX_DEPTH = 32  # nesting of mappings and sequences
YAML_MAX_NODES = 100_000  # scalars, mappings and sequences composed
FRAME_MAX_CHARS = 256

_repr = reprlib.Repr()
_repr.maxlevel = 3
_repr.maxstring = _repr.maxother = 60
_repr.maxlist = _repr.maxtuple = _repr.maxdict = _repr.maxset = 6


def short(value: object, limit: int = 60) -> str:
    """`value` as a one-line repr of at most about `limit` characters, truncated while
    it is built (reprlib), so a huge or self-similar value costs nothing to show.

    Parameters
    ----------
    value : object
    limit : int, optional
        Characters.

    Returns
    -------
    str
        Control characters escaped (`clean`), "..." where cut.
    """
    r = _repr.repr(value)
    r = clean(r)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def clean(text: str, limit: int = 2000) -> str:
    """`text` with control and other non-printable characters escaped (\\n, \\x1b, ...)
    and cut to `limit` characters: safe in one log line.

    Parameters
    ----------
    text : str
    limit : int, optional
        Characters kept before the escapes ("..." marks a cut).

    Returns
    -------
    str
    """
    if len(text) > limit:
        text = text[:limit] + "..."
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def frame_id_problem(frame_id: str, what: str) -> str | None:
    """Why `frame_id` cannot be a frame id (None: it can): at most `FRAME_MAX_CHARS`
    characters, all printable (ROS frame ids are names, never text with controls).

    Parameters
    ----------
    frame_id : str
    what : str
        Names the message in the reason (e.g. "goal", "map").

    Returns
    -------
    str or None
        One line.
    """
    if len(frame_id) > FRAME_MAX_CHARS:
        return f"{what} frame_id has {len(frame_id)} characters, at most {FRAME_MAX_CHARS}"
    if not frame_id.isprintable():
        return f"{what} frame_id {short(frame_id)} holds control characters"
    return None


def open_regular(path: str | Path, what: str, max_bytes: int) -> BinaryIO:
    """A regular file of at most `max_bytes`, opened for reading (binary).

    The file is opened with O_NONBLOCK and checked on its descriptor: a FIFO nobody
    writes, a device (/dev/zero) or a directory is refused at once, without reading.

    Parameters
    ----------
    path : str or Path
    what : str
        Names the file in the error (e.g. "map_yaml").
    max_bytes : int
        The largest size accepted, in bytes.

    Returns
    -------
    BinaryIO
        For the caller to close.

    Raises
    ------
    InputError
        One line naming `what`, the path and the problem.
    """
    where = f"{what} {clean(str(path), 200)}"
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError(f"{where}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{where}: is a directory") from None
    except (OSError, ValueError) as e:  # ValueError: a NUL in the path
        raise InputError(f"{where}: cannot open ({getattr(e, 'strerror', None) or e})") from None
    try:
        _check_mode(os.fstat(fd), where, max_bytes)
        return os.fdopen(fd, "rb", closefd=True)
    except BaseException:
        os.close(fd)
        raise


def _check_mode(st: os.stat_result, where: str, max_bytes: int | None) -> None:
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{where}: is a directory")
    if not stat.S_ISREG(st.st_mode):
        kind = "a named pipe" if stat.S_ISFIFO(st.st_mode) else "a device or socket"
        raise InputError(f"{where}: {kind}, not a regular file")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputError(f"{where}: {st.st_size} bytes, more than the {max_bytes} allowed")


def read_regular(path: str | Path, what: str, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most `max_bytes` (`open_regular`).

    Parameters
    ----------
    path, what, max_bytes
        As `open_regular`.

    Returns
    -------
    bytes

    Raises
    ------
    InputError
        As `open_regular`; a read error; a file that grew past `max_bytes`.
    """
    with open_regular(path, what, max_bytes) as f:
        try:
            data = f.read(max_bytes + 1)
        except OSError as e:
            where = f"{what} {clean(str(path), 200)}"
            raise InputError(f"{where}: cannot read ({e.strerror or e})") from None
    if len(data) > max_bytes:  # grew since it was opened
        raise InputError(f"{what} {clean(str(path), 200)}: more than {max_bytes} bytes")
    return data


def check_regular(path: str | Path, what: str, max_bytes: int | None = None) -> None:
    """`open_regular`'s checks without opening: a `stat`, so it cannot block on a FIFO.

    Parameters
    ----------
    path, what
        As `open_regular`.
    max_bytes : int, optional
        As `open_regular` (default: any size).

    Raises
    ------
    InputError
        As `open_regular`.
    """
    where = f"{what} {clean(str(path), 200)}"
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{where}: no such file") from None
    except (OSError, ValueError) as e:
        raise InputError(f"{where}: cannot read ({getattr(e, 'strerror', None) or e})") from None
    _check_mode(st, where, max_bytes)


def read_text(path: str | Path, what: str, max_bytes: int) -> str:
    """`read_regular`, decoded as UTF-8 (else a one-line InputError).

    Parameters
    ----------
    path, what, max_bytes
        As `open_regular`.

    Returns
    -------
    str
    """
    data = read_regular(path, what, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        where = f"{what} {clean(str(path), 200)}"
        raise InputError(f"{where}: not a text file (byte {e.start} is not UTF-8)") from None


class _LimitedLoader(yaml.SafeLoader):
    """The safe loader, refusing documents nested deeper than YAML_MAX_DEPTH or of more
    than YAML_MAX_NODES nodes, before it recurses into them."""

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent, index):
        self._nodes += 1
        if self._nodes > YAML_MAX_NODES:
            raise yaml.YAMLError(f"more than {YAML_MAX_NODES} nodes")
        self._depth += 1
        try:
            if self._depth > YAML_MAX_DEPTH:
                raise yaml.YAMLError(f"nested deeper than {YAML_MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def load_yaml(text: str, where: str) -> object:
    """Parse one YAML document safely (see `_LimitedLoader`).

    Parameters
    ----------
    text : str
    where : str
        Names the source in the error (e.g. a path).

    Returns
    -------
    object
        The document: a mapping, a sequence, a scalar, or None if empty.

    Raises
    ------
    InputError
        "`where`: invalid YAML [at line N]: problem", for any exception of the parser.
    """
    try:
        return yaml.load(text, Loader=_LimitedLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e) or type(e).__name__
        raise InputError(f"{where}: invalid YAML{at}: {short(problem, 120)}") from None
    except (RecursionError, MemoryError, ValueError, TypeError) as e:
        raise InputError(f"{where}: invalid YAML: {type(e).__name__}") from None
