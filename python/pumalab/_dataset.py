"""One schema per dataset, for the engines (:mod:`pumalab.ray`,
:mod:`pumalab.dask`, :mod:`pumalab.spark`), which need it before the rows.

A topic's columns depend on its data (arrays are named by joint), and the
fleet table's ``joint{k}`` columns on the largest joint count of the set,
so neither is known from the message definitions alone. They are derived
before any bag is read in full:

- a topic's table: from each bag's summary (its topics and types) and the
  first batch of that topic (:data:`pumalab.BATCH_ROWS` messages, which fix
  a table's columns, as for ``export``), then the union over the bags in
  order of first appearance (a type that differs between bags is promoted,
  as ``pyarrow.unify_schemas(promote_options="permissive")`` does);
- the fleet table: the columns of ``analyze --table`` for the largest joint
  count of the bags, each found from the bag's flags, parameters or first
  joint-state message (:func:`pumalab._native.joints`).

Each bag's table is then conformed to the dataset's schema: a column it
lacks is null, the columns are in the schema's order and of its types.
Needs pyarrow.

It also holds what the engines' read tasks share: :func:`local_paths` (the
one place where paths become the inputs workers open), :func:`read_parts`
(a bag's or a window's conformed batches, with a ``source`` column),
:func:`fleet_row_of`, :func:`no_views` and :func:`pandas_of` (the one
Arrow-to-pandas conversion of :mod:`pumalab.dask`).
"""

from __future__ import annotations

import math
import os
from typing import Any, Iterator, List, NamedTuple, Optional, Sequence, Tuple

from . import _native, _msg_path, _path, _paths, _time, Table, BATCH_ROWS


def _pa() -> Any:
    try:
        import pyarrow
    except ImportError as e:  # pragma: no cover - the engines all bring pyarrow
        raise ImportError("the engines need pyarrow: python3 -m pip install pyarrow") from e
    return pyarrow


def topic_schema(paths: Sequence[Any], topic: str, msg_path: Optional[Sequence[Any]] = None) -> Any:
    """The ``pyarrow.Schema`` of ``topic``'s table over ``paths`` (the union).

    Raises :class:`pumalab.Error` when no bag has a decodable message on it.
    """
    pa = _pa()
    from .errors import Error

    from .errors import TopicNotFoundError

    schemas = []
    for p in _paths("paths", paths):
        try:
            native = _native.schema(p, topic, _msg_path(msg_path))
        except TopicNotFoundError:  # this bag has no such topic: the others give the columns
            continue
        if native is not None:
            schemas.append(pa.table(Table(native)).schema)
    if not schemas:
        raise Error(f"{topic}: no message decodes in any of the {len(paths)} bag(s)")
    return pa.unify_schemas(schemas, promote_options="permissive")


def fleet_schema(paths: Sequence[Any], msg_path: Optional[Sequence[Any]] = None, **flags: Any) -> Any:
    """The ``pyarrow.Schema`` of ``analyze --table`` over ``paths``."""
    pa = _pa()
    joints = max((len(_native.joints(p, _msg_path(msg_path), **flags)) for p in _paths("paths", paths)), default=0)
    return pa.table(Table(_native.table_schema(joints))).schema


def fleet_schema_for(joints: int) -> Any:
    """The ``pyarrow.Schema`` of ``analyze --table`` for ``joints`` joints."""
    pa = _pa()
    return pa.table(Table(_native.table_schema(int(joints)))).schema


def joint_count(path: Any, msg_path: Optional[Sequence[Any]] = None, **flags: Any) -> int:
    """How many joints ``analyze`` analyzes in ``path``."""
    return len(_native.joints(_path("path", path), _msg_path(msg_path), **flags))


def conform(table: Any, schema: Any) -> Any:
    """``table`` (a ``pyarrow.Table``) with exactly ``schema``'s columns, in
    its order and types; a column it lacks is all null."""
    pa = _pa()
    cols = []
    for field in schema:
        if field.name in table.column_names:
            c = table.column(field.name)
            if c.type != field.type:
                c = c.cast(field.type)
            cols.append(c)
        else:
            cols.append(pa.nulls(table.num_rows, field.type))
    return pa.Table.from_arrays(cols, schema=schema)


def fleet_row(path: Any, schema: Any, msg_path: Optional[Sequence[Any]] = None, **flags: Any) -> Any:
    """One bag's ``analyze --table`` row as a ``pyarrow.Table`` of ``schema``,
    analyzed on one thread (as ``analyze --jobs N`` analyzes each log)."""
    pa = _pa()
    native, _partial, _warnings = _native.table([_path("path", path)], 1, _msg_path(msg_path), single_thread=True, **flags)
    return conform(pa.table(Table(native)), schema)


def read_part(path: Any, topic: str, schema: Any, start: Any = None, end: Any = None,
              msg_path: Optional[Sequence[Any]] = None) -> Any:
    """One bag's (or one window of it) table of ``topic`` conformed to ``schema``."""
    pa = _pa()
    found, _partial, _warnings = _native.read(_path("path", path), [topic], _time("start", start),
                                             _time("end", end), _msg_path(msg_path))
    if not found:
        return schema.empty_table()
    return conform(pa.table(Table(found[0][2])), schema)


def splits(path: Any, topic: str, target_bytes: int = 128 << 20) -> List[Tuple[Optional[str], Optional[str]]]:
    """Windows of log time ``(start, end)`` (seconds from the log's start,
    as ``cat`` times; end exclusive) that split ``path`` for reading ``topic`` in parallel: one
    per ``target_bytes`` of the file, at most one per chunk; ``[(None,
    None)]`` for a file that needs no split. The windows partition the
    log's time, so every message is in exactly one."""
    import json

    p = _path("path", path)
    try:
        size = os.path.getsize(p) if os.path.isfile(p) else 0
    except OSError:
        size = 0
    if size <= target_bytes:
        return [(None, None)]
    info = json.loads(_native.info(p, None))
    chunks = int(info.get("chunks") or 0)
    duration = int(info.get("duration_ns") or 0)
    if not chunks or duration <= 0:
        return [(None, None)]
    n = max(1, min(chunks, math.ceil(size / target_bytes)))
    if n == 1:
        return [(None, None)]
    # Seconds from the log's start (below 1e9 s: relative, as `cat` reads them).
    edges = [(duration + 1) * i // n for i in range(n + 1)]
    out: List[Tuple[Optional[str], Optional[str]]] = []
    for i in range(n):
        lo = None if i == 0 else _ns_text(edges[i])
        hi = None if i == n - 1 else _ns_text(edges[i + 1])
        out.append((lo, hi))
    return out


def _ns_text(ns: int) -> str:
    """A time from the log's start in ns as the seconds text ``cat`` takes (exact)."""
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


# --- Helpers shared by the engines' read tasks (pumalab.ray, pumalab.dask) ---


class Input(NamedTuple):
    """One log an engine reads: ``open``, the path its workers open, and
    ``source``, the path as the user gave it (the ``source`` column, as
    ``analyze --table`` writes it)."""

    open: str
    source: str


def local_paths(paths: Any) -> List[Input]:
    """The logs an engine reads, as the inputs its workers open.

    The one place where an engine turns its ``paths`` argument into inputs:
    today a path (or a list of them) that every worker sees alike (a local
    disk, NFS, a FUSE mount), each a log file or a rosbag2 bag directory, in
    the order given. A relative path is made absolute here, on the driver
    (a worker's working directory is its own). Object storage (``s3://``)
    would plug in here.
    """
    return [Input(os.path.abspath(p), p) for p in _paths("paths", paths)]


def local_msg_path(msg_path: Optional[Sequence[Any]]) -> Optional[List[str]]:
    """``msg_path`` (directories of ``.msg`` definitions) as the workers
    open them: absolute, as :func:`local_paths`."""
    dirs = _msg_path(msg_path)
    return None if dirs is None else [os.path.abspath(d) for d in dirs]


def fleet_row_of(log: Input, schema: Any, msg_path: Optional[Sequence[Any]] = None, **flags: Any) -> Any:
    """:func:`fleet_row` of ``log``, its ``source`` the path as given."""
    pa = _pa()
    t = fleet_row(log.open, schema, msg_path, **flags)
    if "source" in t.column_names:
        i = t.column_names.index("source")
        t = t.set_column(i, schema.field("source"), pa.array([log.source] * t.num_rows, schema.field("source").type))
    return t


def with_source(table: Any, source: str, name: Optional[str]) -> Any:
    """``table`` with a last column ``name`` holding ``source`` (the path the
    row came from, as ``analyze --table``'s ``source``); unchanged when
    ``name`` is ``None``."""
    if name is None:
        return table
    pa = _pa()
    return table.append_column(pa.field(name, pa.string_view()), pa.array([source] * table.num_rows, pa.string_view()))


def source_schema(schema: Any, name: Optional[str]) -> Any:
    """``schema`` with the ``source`` column of :func:`with_source`."""
    if name is None:
        return schema
    pa = _pa()
    from .errors import ArgumentError

    if name in schema.names:
        raise ArgumentError(f"source_column: the topic already has a column {name!r}; give another name or None")
    return schema.append(pa.field(name, pa.string_view()))


def read_parts(path: str, topic: str, schema: Any, start: Optional[str] = None, end: Optional[str] = None,
               msg_path: Optional[Sequence[Any]] = None, source_column: Optional[str] = None,
               batch_rows: int = BATCH_ROWS, source: Optional[str] = None) -> Iterator[Any]:
    """One bag's (or one window of it) table of ``topic`` as a stream of
    ``pyarrow.Table`` batches conformed to ``schema`` (which includes the
    ``source_column`` if one is named: ``source``, default ``path``), in bounded memory. A bag without
    ``topic`` gives no batch (the dataset's schema comes from the others)."""
    pa = _pa()
    from . import batches
    from .errors import TopicNotFoundError

    topic_fields = schema if source_column is None else pa.schema([f for f in schema if f.name != source_column])
    try:
        stream = batches(path, topic, batch_rows, start, end, msg_path)
    except TopicNotFoundError:
        return
    for t in stream:
        yield conform(with_source(conform(pa.table(t), topic_fields), source or path, source_column), schema)


def topic_rows(path: str, topic: str) -> Optional[int]:
    """How many messages ``path`` has on ``topic``, from its summary
    (``None`` when the summary does not say)."""
    import json

    try:
        info = json.loads(_native.info(path, None))
    except Exception:
        return None
    for t in info.get("topics") or []:
        if t.get("topic") == topic:
            c = t.get("count")
            return int(c) if c is not None else None
    return 0


def pandas_of(table: Any) -> Any:
    """A ``pyarrow.Table`` as a pandas DataFrame with Arrow-backed dtypes
    (``pandas.ArrowDtype``), string_view cast to string first: the one
    conversion of both the partitions and the ``meta`` of
    :mod:`pumalab.dask`, so their dtypes agree (a null keeps an integer
    column's type, which NumPy dtypes would turn into float)."""
    import pandas as pd

    return table.cast(no_views(table.schema)).to_pandas(types_mapper=pd.ArrowDtype)


def _no_view(t: Any) -> Any:
    pa = _pa()
    if pa.types.is_string_view(t):
        return pa.string()
    if pa.types.is_binary_view(t):
        return pa.binary()
    if pa.types.is_list(t):
        return pa.list_(_no_view(t.value_type))
    if pa.types.is_large_list(t):
        return pa.large_list(_no_view(t.value_type))
    return t


def no_views(schema: Any) -> Any:
    """``schema`` with ``string_view`` (``binary_view``) fields as
    ``string`` (``binary``): the layout Ray's and pandas' conversions take
    (pandas' ``ArrowDtype("string_view")`` has no scalar type, which
    ``ray.data.Dataset.to_pandas`` needs)."""
    pa = _pa()
    return pa.schema([pa.field(f.name, _no_view(f.type), f.nullable, f.metadata) for f in schema], metadata=schema.metadata)
