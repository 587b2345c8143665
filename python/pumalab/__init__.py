"""pumalab in Python: robot bags as Arrow tables, and their analysis.

Reads MCAP files, rosbag2 bags (mcap or sqlite3 storage, any compression),
bare ``.db3`` files and ROS 1 ``.bag`` files, with no ROS install, through
the library the ``puma-analyze`` command line uses, so that every result is
the command's own:

- :func:`info`: what a log holds (``info --json``);
- :func:`read`: every topic (or some) as a table, with the columns, names,
  types and values of ``export``'s table of that topic;
- :func:`batches`: one topic as a stream of tables, in bounded memory;
- :func:`messages`: decoded messages as dicts (``cat``'s lines);
- :func:`analyze`: tracking error, limits, t_f, singularity (``analyze --json``);
- :func:`table`: one row per bag (``analyze --table``);
- :func:`convert` and :func:`figures`.

Tables are :class:`Table` objects that implement the Arrow PyCapsule
interface (``__arrow_c_stream__``): ``pyarrow.table(t)``,
``polars.DataFrame(t)`` and ``duckdb`` take them without copying the
columns, and :meth:`Table.to_polars` / :meth:`Table.to_pandas` convert when
those packages are installed (neither is required).

The engines are in :mod:`pumalab.ray`, :mod:`pumalab.dask` and
:mod:`pumalab.spark`. Errors are :class:`pumalab.Error` subclasses
(:mod:`pumalab.errors`); a log read in part gives a
:class:`PartialLogWarning` (or raises with ``strict=True``).

Calls release the GIL while they read, so threads run side by side, and
Ctrl-C stops a long call within about 0.1 s (pumalab installs no signal
handler: it checks Python's own between waits).
"""

from __future__ import annotations

import json
import math
import os
import warnings as _warnings
from decimal import Decimal
from typing import Any, Dict, Iterable, Iterator, List, Optional, Sequence, Union

from . import _native
from .errors import (
    AnalysisError,
    ArgumentError,
    Cancelled,
    Error,
    LogError,
    LogNotFoundError,
    OutputError,
    PartialLogError,
    PartialLogWarning,
    TopicNotFoundError,
)

__version__: str = _native.__version__

#: Rows per batch of :func:`read`'s tables and :func:`batches`' default
#: (the batch ``export`` writes; its first batch fixes a table's columns).
BATCH_ROWS: int = _native.BATCH_ROWS

PathLike = Union[str, "os.PathLike[str]"]
#: A time as ``cat --start/--end`` take it: seconds from the log's start
#: (below 1e9), a Unix time in seconds (1e9 and above), an RFC 3339 string,
#: or a timezone-aware :class:`datetime.datetime`.
TimeLike = Union[int, float, str, Any]

__all__ = [
    "info",
    "read",
    "batches",
    "messages",
    "analyze",
    "table",
    "convert",
    "figures",
    "Table",
    "Tables",
    "Batches",
    "Messages",
    "BATCH_ROWS",
    "Error",
    "LogError",
    "LogNotFoundError",
    "PartialLogError",
    "TopicNotFoundError",
    "ArgumentError",
    "AnalysisError",
    "OutputError",
    "Cancelled",
    "PartialLogWarning",
]


class Table:
    """One table: a topic's messages (one row each), or bags' rows.

    Implements the Arrow PyCapsule interface: ``pyarrow.table(t)``,
    ``polars.DataFrame(t)`` (or ``polars.from_arrow``), ``duckdb.sql("... FROM
    t")`` read it without copying the columns. Strings are Arrow
    ``string_view`` columns (polars' own layout).

    Attributes:
        topic: the topic, for a topic's table (else ``None``).
        type: the topic's message type (``None`` without a schema).
    """

    __slots__ = ("_native", "topic", "type")

    def __init__(self, native: Any, topic: Optional[str] = None, type: Optional[str] = None):
        self._native = native
        self.topic = topic
        self.type = type

    @property
    def num_rows(self) -> int:
        """Rows."""
        return self._native.num_rows

    @property
    def column_names(self) -> List[str]:
        """Column names, in order."""
        return list(self._native.column_names)

    def __len__(self) -> int:
        return self._native.num_rows

    def __repr__(self) -> str:
        what = f" {self.topic!r}" if self.topic is not None else ""
        cols = self.column_names
        shown = ", ".join(cols[:6]) + (", ..." if len(cols) > 6 else "")
        return f"<pumalab.Table{what}: {self.num_rows} rows, {len(cols)} columns ({shown})>"

    def __arrow_c_stream__(self, requested_schema: Any = None) -> Any:
        """The Arrow C stream of the table's batches (a PyCapsule)."""
        return self._native.__arrow_c_stream__(requested_schema)

    def to_arrow(self) -> Any:
        """As a ``pyarrow.Table`` (needs pyarrow)."""
        pa = _require("pyarrow", "to_arrow")
        return pa.table(self)

    def to_polars(self) -> Any:
        """As a ``polars.DataFrame`` (needs polars)."""
        pl = _require("polars", "to_polars")
        return pl.DataFrame(self)

    def to_pandas(self, **kwargs: Any) -> Any:
        """As a ``pandas.DataFrame`` (needs pandas and pyarrow); keyword
        arguments go to ``pyarrow.Table.to_pandas``."""
        _require("pandas", "to_pandas")
        return self.to_arrow().to_pandas(**kwargs)


class Tables(Dict[str, Table]):
    """:func:`read`'s result: topic name to :class:`Table`, in topic order.

    Attributes:
        partial: whether part of the log could not be read or decoded.
        warnings: what was lost or not decoded, as ``export --json`` says it.
    """

    partial: bool
    warnings: List[str]

    def __init__(self, tables: Iterable[Any] = (), partial: bool = False, warnings: Sequence[str] = ()):
        super().__init__(tables)
        self.partial = partial
        self.warnings = list(warnings)


def _require(module: str, what: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"{what}() needs {module}: python3 -m pip install {module}") from e


def _path(name: str, value: Any) -> str:
    if isinstance(value, (str, os.PathLike)):
        p = os.fspath(value)
        if isinstance(p, str):
            return p
    raise TypeError(f"{name} must be a path (str or os.PathLike), not {type(value).__name__}")


def _paths(name: str, value: Any) -> List[str]:
    if isinstance(value, (str, os.PathLike)):
        return [_path(name, value)]
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"{name} must be a path or a list of paths, not {type(value).__name__}") from None
    if not items:
        raise ArgumentError(f"{name}: no path given")
    return [_path(name, v) for v in items]


def _topics(name: str, value: Any) -> Optional[List[str]]:
    if value is None:
        return None
    if isinstance(value, str):
        return [value]
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"{name} must be a topic name or a list of them, not {type(value).__name__}") from None
    for t in items:
        if not isinstance(t, str):
            raise TypeError(f"{name} must hold topic names (str), not {type(t).__name__}")
    return items


def _msg_path(value: Any) -> Optional[List[str]]:
    if value is None:
        return None
    return _paths("msg_path", value)


def _time(name: str, value: Any) -> Optional[str]:
    """A time as the text ``cat --start/--end`` take."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise TypeError(f"{name} must be seconds, an RFC 3339 string or a datetime, not bool")
    if isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ArgumentError(f"{name}: {value} is not a time")
        if value < 0:
            raise ArgumentError(f"{name}: {value} is negative; times are seconds from the log's start or Unix times")
        text = format(Decimal(repr(value)), "f")
        return text
    isoformat = getattr(value, "isoformat", None)
    if callable(isoformat) and hasattr(value, "tzinfo"):
        if value.tzinfo is None or value.utcoffset() is None:
            raise ArgumentError(f"{name}: {value!r} has no timezone; give an aware datetime (e.g. tzinfo=timezone.utc)")
        return isoformat()
    raise TypeError(f"{name} must be seconds, an RFC 3339 string or a datetime, not {type(value).__name__}")


def _partial(partial: bool, warnings: Sequence[str], strict: bool, source: str) -> None:
    """Warns (or raises, when strict) of a result read in part."""
    if not partial:
        return
    lost = "; ".join(warnings) if warnings else "part of the log could not be read"
    if strict:
        raise PartialLogError(f"{source}: read in part: {lost}")
    _warnings.warn(PartialLogWarning(f"{source}: read in part: {lost}"), stacklevel=3)


def _name_topics(argument: str, call: Any) -> Any:
    """Runs ``call``, naming ``argument`` in a TopicNotFoundError."""
    try:
        return call()
    except TopicNotFoundError as e:
        raise TopicNotFoundError(f"{argument}: {e}") from None


def info(path: PathLike, *, msg_path: Optional[Sequence[PathLike]] = None) -> Dict[str, Any]:
    """What a log holds, as ``puma-analyze info --json`` prints it.

    Args:
        path: an ``.mcap``, ``.db3`` or ``.bag`` file, or a rosbag2 bag directory.
        msg_path: directories of ROS 2 ``.msg`` definitions, for sqlite3 bags
            that keep none (as ``--msg-path``).

    Returns:
        A dict: files, times (ns and ISO 8601), topics with types and
        counts, compression, metadata, attachments, and what is damaged.
    """
    return json.loads(_native.info(_path("path", path), _msg_path(msg_path)))


def read(
    path: PathLike,
    topics: Union[None, str, Sequence[str]] = None,
    start: Optional[TimeLike] = None,
    end: Optional[TimeLike] = None,
    msg_path: Optional[Sequence[PathLike]] = None,
    *,
    strict: bool = False,
) -> Tables:
    """Every topic of a log (or ``topics``) as a table.

    Each table has the columns, names, types and values of ``puma-analyze
    export``'s table of that topic, for every format alike (service events
    included): ``log_time_ns`` and ``t_s`` (seconds from the log's start),
    then the message's fields flattened with ``.`` (``header.stamp.sec``;
    arrays beside joint names named by joint, ``position.q1``; others by
    index). The whole tables are held in memory (plus a bounded working
    set); for a log larger than memory use :func:`batches`.

    Args:
        path: an ``.mcap``, ``.db3`` or ``.bag`` file, or a rosbag2 bag directory.
        topics: a topic or a list of them (default: every topic).
        start: first log time read (inclusive): seconds from the log's start,
            a Unix time in seconds, an RFC 3339 string or an aware datetime.
        end: log time to stop at (exclusive), as for ``start``.
        msg_path: directories of ``.msg`` definitions (``--msg-path``).
        strict: raise :class:`PartialLogError` instead of warning when part
            of the log cannot be read.

    Returns:
        :class:`Tables`: a dict of topic to :class:`Table`, with
        ``.partial`` and ``.warnings``. A topic none of whose messages
        decode has no table (and a warning).

    Raises:
        LogNotFoundError, LogError, TopicNotFoundError, ArgumentError.
    """
    p = _path("path", path)
    wanted = _topics("topics", topics)
    found, partial, warnings = _name_topics(
        "topics",
        lambda: _native.read(p, wanted, _time("start", start), _time("end", end), _msg_path(msg_path)),
    )
    result = Tables(((t, Table(n, t, ty)) for t, ty, n in found), partial, warnings)
    _partial(partial, warnings, strict, p)
    return result


class _Stream:
    """What :class:`Batches` and :class:`Messages` share: a native stream
    iterated once, whose end warns (or raises, when strict) of a log read
    in part."""

    def __init__(self, native: Any, source: str, strict: bool):
        self._native = native
        self._source = source
        self._strict = strict
        self._done = False

    def __iter__(self) -> Any:
        return self

    def _next_native(self) -> Any:
        """The native stream's next item; at its end, the partial warning once."""
        try:
            return next(self._native)
        except StopIteration:
            if not self._done:
                self._done = True
                _partial(bool(self._native.partial), self._native.warnings, self._strict, self._source)
            raise

    @property
    def partial(self) -> Optional[bool]:
        """Whether part of the log could not be read (``None`` until the end)."""
        return self._native.partial

    @property
    def warnings(self) -> List[str]:
        """What was lost or not decoded (complete at the end)."""
        return list(self._native.warnings)


class Batches(_Stream):
    """One topic's table as a stream of :class:`Table` batches
    (:func:`batches`). Iterate it once; ``partial`` and ``warnings`` are
    complete when the iteration ends. :meth:`to_arrow_reader` gives a
    ``pyarrow.RecordBatchReader`` of the same stream."""

    def __init__(self, native: Any, topic: str, source: str, strict: bool):
        super().__init__(native, source, strict)
        self.topic = topic

    def __iter__(self) -> "Batches":
        return self

    def __next__(self) -> Table:
        return Table(self._next_native(), self.topic)

    def to_arrow_reader(self) -> Any:
        """The rest of the stream as a ``pyarrow.RecordBatchReader`` (needs pyarrow)."""
        pa = _require("pyarrow", "to_arrow_reader")
        first = next(self, None)
        if first is None:
            raise Error(f"{self._source}: {self.topic}: no message decodes; no columns to give")
        head = pa.table(first)

        def gen() -> Iterator[Any]:
            yield from head.to_batches()
            for t in self:
                yield from pa.table(t).cast(head.schema).to_batches()

        return pa.RecordBatchReader.from_batches(head.schema, gen())


def batches(
    path: PathLike,
    topic: str,
    batch_rows: int = BATCH_ROWS,
    start: Optional[TimeLike] = None,
    end: Optional[TimeLike] = None,
    msg_path: Optional[Sequence[PathLike]] = None,
    *,
    strict: bool = False,
) -> Batches:
    """One topic's table as a stream of tables of ``batch_rows`` rows, in
    bounded memory whatever the log's length (one batch being built, one
    waiting). The columns are those of :func:`read`'s table, fixed by the
    first batch (a column first seen later is dropped, with a warning).

    Args:
        path: the log.
        topic: the topic.
        batch_rows: rows per batch (at least 1).
        start, end, msg_path, strict: as for :func:`read`.
    """
    p = _path("path", path)
    if not isinstance(topic, str):
        raise TypeError(f"topic must be a topic name (str), not {type(topic).__name__}")
    if isinstance(batch_rows, bool) or not isinstance(batch_rows, int):
        raise TypeError(f"batch_rows must be an int, not {type(batch_rows).__name__}")
    if batch_rows < 1:
        raise ArgumentError(f"batch_rows: {batch_rows} is not a positive number of rows")
    native = _name_topics(
        "topic",
        lambda: _native.batches(p, topic, batch_rows, _time("start", start), _time("end", end), _msg_path(msg_path)),
    )
    return Batches(native, topic, p, strict)


class Messages(_Stream):
    """Decoded messages as dicts, in log-time order (:func:`messages`):
    ``{"log_time": ns, "topic": ..., "type": ..., "message": {...}}``, as
    ``puma-analyze cat`` prints them."""

    def __init__(self, native: Any, source: str, strict: bool):
        super().__init__(native, source, strict)
        self._chunk: List[str] = []
        self._at = 0

    def __iter__(self) -> "Messages":
        return self

    def __next__(self) -> Dict[str, Any]:
        while self._at >= len(self._chunk):
            self._chunk = self._next_native()
            self._at = 0
        line = self._chunk[self._at]
        self._at += 1
        return json.loads(line)


def messages(
    path: PathLike,
    topics: Union[None, str, Sequence[str]] = None,
    start: Optional[TimeLike] = None,
    end: Optional[TimeLike] = None,
    msg_path: Optional[Sequence[PathLike]] = None,
    *,
    strict: bool = False,
) -> Messages:
    """Decoded messages as dicts, as ``puma-analyze cat`` prints them
    (NaN and infinities as strings, ``uint8[]`` as lists of numbers).

    Args:
        path: the log.
        topics: a topic or a list of them (default: every topic).
        start, end, msg_path, strict: as for :func:`read`.
    """
    p = _path("path", path)
    wanted = _topics("topics", topics)
    native = _name_topics(
        "topics",
        lambda: _native.messages(p, wanted, _time("start", start), _time("end", end), _msg_path(msg_path)),
    )
    return Messages(native, p, strict)


_FLAGS_DOC = """
    The flags are ``analyze``'s, as keywords (``-`` as ``_``): ``actual``,
    ``reference``, ``pose``, ``pose_reference`` (topics), ``max_lag`` (s),
    ``joints`` (a list of names), the limits ``q_min``, ``q_max``,
    ``qd_max``, ``qdd_max``, ``qddd_max``, ``tau_max`` (one number for all
    joints or a list, one per joint), ``model``, ``urdf`` (a path), ``tip``
    and ``sigma_min``. A value means what it means on the command line and
    is refused alike (:class:`ArgumentError`, naming the keyword); a keyword
    that is not a flag is a ``TypeError``.
"""


def analyze(
    path: PathLike,
    *,
    msg_path: Optional[Sequence[PathLike]] = None,
    strict: bool = False,
    **flags: Any,
) -> Any:
    """One run's analysis, as ``puma-analyze analyze --json`` prints it:
    tracking error, limit violations, t_f, lag, singularity proximity.

    Args:
        path: the log (a directory of several logs gives a list, as the CLI).
        msg_path, strict: as for :func:`read`.
        **flags: ``analyze``'s flags (below).
    """
    p = _path("path", path)
    r = json.loads(_native.analyze([p], _msg_path(msg_path), **flags))
    for one in r if isinstance(r, list) else [r]:
        if one.get("partial"):
            _partial(True, one.get("warnings", []), strict, one.get("source", p))
    return r


def table(
    paths: Union[PathLike, Sequence[PathLike]],
    jobs: Optional[int] = None,
    *,
    msg_path: Optional[Sequence[PathLike]] = None,
    strict: bool = False,
    **flags: Any,
) -> Table:
    """One row per bag, as ``puma-analyze analyze PATHS --table`` writes it
    (directories expanded into their logs, in path order).

    Args:
        paths: logs, bag directories or directories of them.
        jobs: logs analyzed at once (default: the number of cores).
        msg_path, strict: as for :func:`read`.
        **flags: ``analyze``'s flags (below).
    """
    ps = _paths("paths", paths)
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int)):
        raise TypeError(f"jobs must be an int, not {type(jobs).__name__}")
    if jobs is not None and jobs < 1:
        raise ArgumentError(f"jobs: {jobs} is not a positive number")
    native, partial, warnings = _native.table(ps, jobs, _msg_path(msg_path), **flags)
    _partial(partial, warnings, strict, ", ".join(ps))
    return Table(native)


def convert(
    src: PathLike,
    dst: PathLike,
    topics: Union[None, str, Sequence[str]] = None,
    *,
    force: bool = False,
    msg_path: Optional[Sequence[PathLike]] = None,
    strict: bool = False,
) -> Dict[str, Any]:
    """Any log as one indexed MCAP file (``puma-analyze convert``), written
    atomically; ``dst`` is not replaced unless ``force``.

    Returns:
        The report of ``convert --json`` (messages, channels, chunks, what was lost).
    """
    s, d = _path("src", src), _path("dst", dst)
    r = json.loads(_native.convert(s, d, _topics("topics", topics), bool(force), _msg_path(msg_path)))
    _partial(bool(r.get("partial")), r.get("warnings", []), strict, s)
    return r


def figures(
    path: Union[PathLike, Sequence[PathLike]],
    out_dir: PathLike,
    *,
    jobs: Optional[int] = None,
    msg_path: Optional[Sequence[PathLike]] = None,
    strict: bool = False,
    **flags: Any,
) -> Dict[str, Any]:
    """The report's figures of each run (PNG) and ``CAPTIONS.md`` in
    ``out_dir``, as ``puma-analyze figures`` renders them.

    Returns:
        What ``figures --json`` prints: the figures (file, caption, report
        figure), the runs, ``partial`` and ``warnings``.
    """
    ps = _paths("path", path)
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ArgumentError(f"jobs: {jobs!r} is not a positive int")
    r = json.loads(_native.figures(ps, _path("out_dir", out_dir), jobs, _msg_path(msg_path), **flags))
    _partial(bool(r.get("partial")), r.get("warnings", []), strict, ", ".join(ps))
    return r


analyze.__doc__ = (analyze.__doc__ or "") + _FLAGS_DOC
table.__doc__ = (table.__doc__ or "") + _FLAGS_DOC
figures.__doc__ = (figures.__doc__ or "") + _FLAGS_DOC
