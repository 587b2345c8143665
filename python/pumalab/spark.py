"""pumalab on Apache Spark: bags as Spark DataFrames, and one row per bag.

This module owns the Spark integration:

- :func:`analyze_bags`: one row per bag, the row of ``puma-analyze analyze
  --table`` (:func:`pumalab.table`), computed on the executors through
  ``DataFrame.mapInArrow``: each task analyzes its bags with
  :func:`pumalab._dataset.fleet_row`, one thread per bag (as ``analyze
  --jobs N`` does), so the Arrow path is used end to end;
- :func:`read_bags`: one topic of many bags as one DataFrame, with the
  values of ``export``'s table of that topic, one task per bag (or per time
  window of a large MCAP, :func:`pumalab._dataset.splits`);
- :func:`register`: the Spark 4 Python Data Source ``pumalab``::

      pumalab.spark.register(spark)
      df = (spark.read.format("pumalab").option("topic", "/joint_states")
            .load("runs/a.mcap,runs/b.mcap"))

- :func:`nest`, :func:`spark_arrow_schema`, :func:`to_spark_arrow`,
  :func:`spark_schema`: how pumalab's Arrow tables meet Spark (below).

**One schema before the rows.** ``mapInArrow`` needs the output schema
first, so each bag is looked up before it is read: its joint count
(:func:`pumalab._dataset.joint_count`; the largest gives
:func:`pumalab._dataset.fleet_schema_for`) for :func:`analyze_bags`; its
topic's first-batch columns and its read windows for :func:`read_bags`,
unified on the driver in path order (a column a bag lacks is null; a type
that differs is promoted; a bag without the topic adds no rows, and a topic
in no bag is :class:`pumalab.TopicNotFoundError`). The look-ups run on the driver when it sees
every bag and there are at most :data:`DRIVER_LOOKUP_MAX` of them, else as
one cheap Spark job over the paths, so paths are the ones the executors
see (``discover="cluster"`` forces the job, ``"driver"`` the driver).

**Dotted names become struct columns.** export flattens a message with
``.`` (``header.stamp.sec``, ``position.q1``), and Spark resolves a dot as a
nested field, so flat names would need backquotes everywhere
(``UNRESOLVED_COLUMN`` otherwise). pumalab nests them instead (:func:`nest`):
``header`` is ``struct<stamp: struct<sec, nanosec>, frame_id>``,
``position`` is ``struct<q1, q2, q3>``, so ``SELECT header.stamp.sec,
position.q1 FROM t`` works as written. Names without a dot
(``log_time_ns``, ``t_s``, and every ``--table`` column) stay top level. A
struct whose fields are the indices ``0 .. n-1`` of one type (export's
arrays named by index: ``name.0``, ``transforms.0.header.frame_id``)
becomes an ``array`` of ``n`` elements (``name[0]``,
``transforms[1].child_frame_id``); a row with fewer elements has nulls
there (a missing struct element is a struct of nulls), as export's table
has. A name that clashes (``a`` and ``a.b`` both columns, an empty
segment) stays flat, as it is.

**Unsigned integers.** Spark has no unsigned types (an Arrow ``uint64``
makes Spark drop the Arrow path for a row-by-row conversion), so they are
mapped to the next wider signed type: ``uint8`` -> ``smallint`` (int16),
``uint16`` -> ``int`` (int32), ``uint32`` -> ``bigint`` (int64), and
``uint64`` -> ``bigint`` (int64) with a checked cast: a value at or above
2**63 fails the task naming the column and the bag (pumalab's ``uint64``
are times in ns, counts and nanoseconds, far below it). ``string_view``
columns become ``string``; ``large_string`` stays as Spark takes it.

**Workers must find pumalab and pyarrow.** Spark's Python workers run
``PYSPARK_PYTHON`` (default ``python3``): set it (and
``PYSPARK_DRIVER_PYTHON``) to the interpreter that has pumalab and pyarrow
installed, on every executor, before the session starts::

      PYSPARK_PYTHON=$(which python) spark-submit job.py

Needs pyspark >= 4.0 (``mapInArrow``, ``DataFrame.toArrow``, the Python Data
Source API) and pyarrow.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple

from . import _native, BATCH_ROWS
from . import _dataset

__all__ = [
    "analyze_bags",
    "read_bags",
    "register",
    "nest",
    "nest_schema",
    "spark_arrow_type",
    "spark_arrow_schema",
    "to_spark_arrow",
    "spark_schema",
    "PumalabDataSource",
]


def _pa() -> Any:
    return _dataset._pa()


# --- Arrow types Spark takes ----------------------------------------------------------


def spark_arrow_type(t: Any) -> Any:
    """The Arrow type Spark takes for ``t``: unsigned integers widened to a
    signed type (``uint64`` to ``int64``), ``string_view`` to ``string``,
    recursively through structs and lists."""
    pa = _pa()
    types = pa.types
    if types.is_uint8(t):
        return pa.int16()
    if types.is_uint16(t):
        return pa.int32()
    if types.is_uint32(t) or types.is_uint64(t):
        return pa.int64()
    if t == pa.string_view():
        return pa.string()
    if t == pa.binary_view():
        return pa.binary()
    if types.is_struct(t):
        return pa.struct([f.with_type(spark_arrow_type(f.type)) for f in t])
    if types.is_list(t) or types.is_large_list(t) or types.is_fixed_size_list(t):
        return pa.list_(t.value_field.with_type(spark_arrow_type(t.value_type)))
    return t


def _map_schema(schema: Any) -> Any:
    pa = _pa()
    return pa.schema([f.with_type(spark_arrow_type(f.type)) for f in schema], metadata=schema.metadata)


def _map_array(arr: Any, target: Any, name: str, source: str) -> Any:
    """``arr`` cast to ``target`` (checked: an unsigned value beyond the
    signed type fails, naming the column and the bag)."""
    if arr.type == target:
        return arr
    pa = _pa()
    try:
        return arr.cast(target, safe=True)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as e:
        raise OverflowError(f"{source}: column {name!r}: {arr.type} does not fit Spark's {target}: {e}") from None


# --- nesting dotted names ---------------------------------------------------------------


def _plan(names: Sequence[str]) -> List[Tuple[str, Any]]:
    """The nesting of flat ``names``: a list of (top-level name, node),
    where a node is the index of a flat column (a leaf) or an ordered dict
    of segment -> node."""
    whole = set(names)
    flat: Dict[str, Any] = {}
    for i, name in enumerate(names):
        segs = name.split(".")
        clash = (len(segs) > 1 and (any(not s for s in segs)
                                    or any(".".join(segs[:k]) in whole for k in range(1, len(segs)))))
        if len(segs) == 1 or clash:
            flat[name] = i
            continue
        node = flat.setdefault(segs[0], {})
        if not isinstance(node, dict):  # a flat name equal to a prefix: handled by clash
            flat[name] = i
            continue
        for s in segs[1:-1]:
            node = node.setdefault(s, {})
        node[segs[-1]] = i
    return list(flat.items())


def _indices(node: Dict[str, Any]) -> Optional[List[str]]:
    """The keys of ``node`` in index order when they are exactly 0..n-1."""
    keys = list(node)
    if not keys or not all(k.isdigit() and (k == "0" or not k.startswith("0")) for k in keys):
        return None
    order = sorted(keys, key=int)
    if [int(k) for k in order] != list(range(len(order))):
        return None
    return order


def _nest_type(node: Any, fields: Sequence[Any]) -> Any:
    pa = _pa()
    if not isinstance(node, dict):
        return fields[node].type
    children = [(k, _nest_type(v, fields)) for k, v in node.items()]
    order = _indices(node)
    if order is not None:
        kinds = {t for _, t in children}
        if len(kinds) == 1:
            return pa.list_(kinds.pop())
    return pa.struct([pa.field(k, t) for k, t in children])


def nest_schema(schema: Any) -> Any:
    """The schema of :func:`nest` of a table of ``schema``."""
    pa = _pa()
    fields = list(schema)
    plan = _plan([f.name for f in fields])
    return pa.schema([pa.field(name, _nest_type(node, fields)) for name, node in plan])


def _nest_array(node: Any, cols: Sequence[Any], rows: int) -> Any:
    pa = _pa()
    if not isinstance(node, dict):
        return cols[node]
    children = [(k, _nest_array(v, cols, rows)) for k, v in node.items()]
    order = _indices(node)
    if order is not None and len({c.type for _, c in children}) == 1:
        import numpy as np

        by_key = dict(children)
        n = len(order)
        values = pa.concat_arrays([by_key[k] for k in order])
        # Row-major: row i's elements are values[j * rows + i] for j in 0..n.
        take = (np.arange(n, dtype=np.int64)[None, :] * rows + np.arange(rows, dtype=np.int64)[:, None]).ravel()
        values = values.take(pa.array(take))
        offsets = pa.array(np.arange(0, rows * n + 1, n, dtype=np.int32))
        return pa.ListArray.from_arrays(offsets, values)
    return pa.StructArray.from_arrays([c for _, c in children], names=[k for k, _ in children])


def _nest_batch(batch: Any, plan: List[Tuple[str, Any]], schema: Any) -> Any:
    pa = _pa()
    cols = list(batch.columns)
    arrays = [_nest_array(node, cols, batch.num_rows) for _, node in plan]
    return pa.RecordBatch.from_arrays(arrays, schema=schema)


def nest(table: Any) -> Any:
    """``table`` (a ``pyarrow.Table`` or ``RecordBatch`` with export's
    dotted names) with its dotted names nested into struct (and array)
    columns, as the module's docstring says."""
    pa = _pa()
    schema = nest_schema(table.schema)
    plan = _plan(table.schema.names)
    if isinstance(table, pa.RecordBatch):
        return _nest_batch(table, plan, schema)
    batches = [_nest_batch(b, plan, schema) for b in table.combine_chunks().to_batches()]
    return pa.Table.from_batches(batches, schema=schema)


# --- what Spark receives ------------------------------------------------------------------


def spark_arrow_schema(schema: Any, nested: bool = True) -> Any:
    """The Arrow schema Spark receives for pumalab tables of ``schema``:
    types mapped (:func:`spark_arrow_type`), then dotted names nested
    (:func:`nest_schema`) unless ``nested=False``."""
    mapped = _map_schema(schema)
    return nest_schema(mapped) if nested else mapped


def to_spark_arrow(table: Any, source: str = "table", nested: bool = True) -> Any:
    """``table`` (a ``pyarrow.Table``) as Spark receives it: each column
    cast to :func:`spark_arrow_type` (checked), then nested."""
    pa = _pa()
    mapped = _map_schema(table.schema)
    cols = []
    for field, target in zip(table.schema, mapped):
        c = table.column(field.name)
        chunks = [_map_array(ch, target.type, field.name, source) for ch in c.chunks]
        cols.append(pa.chunked_array(chunks, type=target.type))
    out = pa.Table.from_arrays(cols, schema=mapped)
    return nest(out) if nested else out


def spark_schema(arrow_schema: Any) -> Any:
    """A ``pyspark.sql.types.StructType`` for an Arrow schema that
    :func:`spark_arrow_schema` made."""
    from pyspark.sql.pandas.types import from_arrow_schema

    return from_arrow_schema(arrow_schema)


def _batches(table: Any, rows: int = BATCH_ROWS) -> Iterator[Any]:
    for b in table.to_batches(max_chunksize=rows):
        yield b


# --- the jobs -----------------------------------------------------------------------------


def _check_flags(flags: Dict[str, Any]) -> None:
    known = [name for name, _ in _native.run_flags()]
    for k in flags:
        if k not in known:
            raise TypeError(f"unexpected keyword argument {k!r}; analyze's flags are: {', '.join(known)}")


def _index_frame(spark: Any, n: int, partitions: Optional[int]) -> Any:
    """A DataFrame of ``id`` 0..n-1 in ``partitions`` partitions (default:
    one per item, at most the session's default parallelism x 4)."""
    if partitions is None:
        try:
            par = int(spark.sparkContext.defaultParallelism)
        except Exception:  # Spark Connect has no SparkContext
            par = 2
        partitions = max(1, min(n, par * 4))
    if isinstance(partitions, bool) or not isinstance(partitions, int) or partitions < 1:
        raise ValueError(f"partitions: {partitions!r} is not a positive number")
    return spark.range(0, n, 1, min(partitions, n))


def _task_cpus() -> int:
    """The cores Spark gave this task (``spark.task.cpus``, default 1)."""
    try:
        from pyspark import TaskContext

        ctx = TaskContext.get()
        return max(1, int(ctx.cpus())) if ctx is not None else 1
    except Exception:
        return 1


def _ids(batches: Iterator[Any]) -> Iterator[int]:
    for b in batches:
        for i in b.column(0).to_pylist():
            yield int(i)


#: Up to this many bags, all of which the driver sees, are looked up on the
#: driver (``discover="auto"``); more, or one it does not see, by a Spark job.
DRIVER_LOOKUP_MAX: int = 32


def _discover(spark: Any, ps: List[str], look: Any, partitions: Optional[int], discover: str) -> List[str]:
    """``look(path) -> str`` of every path, in order: on the driver (threads)
    or in one Spark job over the paths (``discover``: ``"auto"``,
    ``"driver"``, ``"cluster"``)."""
    import os

    if discover not in ("auto", "driver", "cluster"):
        raise ValueError(f"discover: {discover!r} is not 'auto', 'driver' or 'cluster'")
    if discover == "driver" or (discover == "auto" and len(ps) <= DRIVER_LOOKUP_MAX
                                and all(os.path.exists(p) for p in ps)):
        with ThreadPoolExecutor(max_workers=max(1, min(len(ps), os.cpu_count() or 1))) as pool:
            return list(pool.map(look, ps))
    pa = _pa()
    out = pa.schema([("id", pa.int64()), ("found", pa.string())])

    def job(batches: Iterator[Any]) -> Iterator[Any]:
        for i in _ids(batches):
            yield pa.RecordBatch.from_pydict({"id": [i], "found": [look(ps[i])]}, schema=out)

    got = _index_frame(spark, len(ps), partitions).mapInArrow(job, "id long, found string").collect()
    return [r[1] for r in sorted(got, key=lambda r: r[0])]


def analyze_bags(spark: Any, paths: Sequence[Any], *, msg_path: Optional[Sequence[Any]] = None,
                 partitions: Optional[int] = None, discover: str = "auto", **flags: Any) -> Any:
    """One row per bag, the row of ``puma-analyze analyze PATHS --table``,
    as a ``pyspark.sql.DataFrame`` computed on the executors.

    Args:
        spark: the ``SparkSession``.
        paths: the bags (files or bag directories) as the executors see them.
        msg_path: directories of ``.msg`` definitions (``--msg-path``).
        partitions: Spark tasks (default: one per bag, at most 4 x the
            default parallelism). Each bag is analyzed on one thread
            (:func:`pumalab._dataset.fleet_row`); a task runs
            ``spark.task.cpus`` of its bags at once (default 1).
        discover: where the joint counts are found: ``"auto"`` (on the
            driver for up to :data:`DRIVER_LOOKUP_MAX` bags it sees, else by
            a Spark job), ``"driver"`` or ``"cluster"``.
        **flags: ``analyze``'s flags (as for :func:`pumalab.analyze`).

    The schema is that of ``--table`` for the largest joint count of the
    bags (looked up as ``discover`` says), with the unsigned mapping of the module's
    docstring (``start_ns``, ``messages``, ``violations``,
    ``violation_samples`` are ``bigint``); the ``--table`` has no dotted
    names, so nothing is nested. A bag that cannot be read fails the job
    with pumalab's error, naming the file.
    """
    # Absolute on the driver (an executor's working directory is its own);
    # `source` keeps each path as given, as `--table` writes it.
    logs = _dataset.local_paths(paths)
    ps = [log.open for log in logs]
    mp = _dataset.local_msg_path(msg_path)
    _check_flags(flags)
    found = _discover(spark, ps, lambda p: str(_dataset.joint_count(p, mp, **flags)), partitions, discover)
    joints = max((int(n) for n in found), default=0)
    ids = _index_frame(spark, len(ps), partitions)
    native_schema = _dataset.fleet_schema_for(joints)
    out_schema = spark_arrow_schema(native_schema, nested=False)

    def rows(batches: Iterator[Any]) -> Iterator[Any]:
        mine = list(_ids(batches))
        if not mine:
            return

        def one(i: int) -> Any:
            row = _dataset.fleet_row_of(logs[i], native_schema, mp, **flags)
            return to_spark_arrow(row, logs[i].source, nested=False)

        with ThreadPoolExecutor(max_workers=max(1, min(len(mine), _task_cpus()))) as pool:
            for t in pool.map(one, mine):
                yield from _batches(t.cast(out_schema))

    return ids.mapInArrow(rows, spark_schema(out_schema))


def _look(path: str, topic: str, mp: Optional[List[str]], need_schema: bool, split_bytes: int) -> str:
    """One bag's look-up for reading ``topic``, as JSON: its flat schema
    (base64 of the Arrow IPC schema; empty when no message decodes or
    the bag lacks the topic), its read windows, and whether it has the topic."""
    import base64

    from .errors import TopicNotFoundError

    pa = _pa()
    s = ""
    try:
        native = _native.schema(path, topic, mp) if need_schema else None
        if need_schema:
            splits = _dataset.splits(path, topic, split_bytes)
        else:
            # Without a schema to find, ask the reader whether the topic is there at all.
            topics = {t.get("topic", t.get("name")) for t in json.loads(_native.info(path, mp)).get("topics", [])}
            if topic not in topics:
                raise TopicNotFoundError(topic)
            splits = _dataset.splits(path, topic, split_bytes)
    except TopicNotFoundError:
        return json.dumps({"schema": "", "splits": [], "has": False})
    if native is not None:
        s = base64.b64encode(pa.table(_dataset.Table(native)).schema.serialize().to_pybytes()).decode()
    return json.dumps({"schema": s, "splits": splits, "has": True})


def _unify(found: List[Dict[str, Any]], topic: str, count: int) -> Any:
    """The union of the looked-up schemas, in path order (permissive promotion)."""
    import base64

    from .errors import Error, TopicNotFoundError

    pa = _pa()
    if not any(g["has"] for g in found):
        raise TopicNotFoundError(f"{topic}: not in any of the {count} bag(s)")
    schemas = [pa.ipc.read_schema(pa.py_buffer(base64.b64decode(g["schema"]))) for g in found if g["schema"]]
    if not schemas:
        raise Error(f"{topic}: no message decodes in any of the {count} bag(s)")
    return pa.unify_schemas(schemas, promote_options="permissive")


def _parts_and_schemas(spark: Any, ps: List[str], topic: str, mp: Optional[List[str]],
                       need_schema: bool, discover: str, split_bytes: int) -> Tuple[List[Tuple[str, Optional[str], Optional[str]]], Any]:
    """The read tasks (path, start, end) of ``topic`` over ``ps`` (a bag
    that lacks the topic has none: it adds no rows) and the unified topic
    schema (``None`` when not ``need_schema``)."""
    got = [json.loads(f) for f in _discover(spark, ps, lambda p: _look(p, topic, mp, need_schema, split_bytes), None, discover)]
    parts = [(p, lo, hi) for p, g in zip(ps, got) for lo, hi in g["splits"]]
    if not need_schema and not parts:
        from .errors import TopicNotFoundError

        raise TopicNotFoundError(f"{topic}: not in any of the {len(ps)} bag(s)")
    return parts, (_unify(got, topic, len(ps)) if need_schema else None)


def _read_part(part: Tuple[str, Optional[str], Optional[str]], topic: str, native_schema: Any,
               mp: Optional[List[str]], out_schema: Any, nested: bool) -> Iterator[Any]:
    path, lo, hi = part
    t = _dataset.read_part(path, topic, native_schema, lo, hi, mp)
    t = to_spark_arrow(t, path, nested=nested)
    yield from _batches(t.cast(out_schema) if t.schema != out_schema else t)


def read_bags(spark: Any, paths: Sequence[Any], topic: str, *, msg_path: Optional[Sequence[Any]] = None,
              schema: Any = None, nested: bool = True, discover: str = "auto",
              split_bytes: int = 128 << 20) -> Any:
    """``topic`` of every bag in ``paths`` as one ``pyspark.sql.DataFrame``:
    the rows of ``export``'s table of the topic, bag after bag, with the
    dotted names nested and the types mapped (module docstring). One task
    per bag, or per time window of a large MCAP (:func:`pumalab._dataset.splits`).

    Args:
        spark: the ``SparkSession``.
        paths: the bags as the executors see them.
        topic: the topic.
        msg_path: directories of ``.msg`` definitions (``--msg-path``).
        schema: the topic's flat ``pyarrow.Schema`` (export's names and
            types), to skip deriving it (the union of each bag's first batch).
        nested: nest dotted names into structs (default) or keep them flat.
        discover: where each bag's first batch and windows are looked up
            (as for :func:`analyze_bags`).
        split_bytes: a file larger than this is read in time windows, about
            one per ``split_bytes`` of the file (at most one per chunk),
            each a task.
    """
    ps = [log.open for log in _dataset.local_paths(paths)]
    if not isinstance(topic, str):
        raise TypeError(f"topic must be a topic name (str), not {type(topic).__name__}")
    mp = _dataset.local_msg_path(msg_path)
    if isinstance(split_bytes, bool) or not isinstance(split_bytes, int) or split_bytes < 1:
        raise ValueError(f"split_bytes: {split_bytes!r} is not a positive number")
    parts, found = _parts_and_schemas(spark, ps, topic, mp, schema is None, discover, split_bytes)
    native_schema = schema if schema is not None else found
    out_schema = spark_arrow_schema(native_schema, nested=nested)
    ids = spark.range(0, len(parts), 1, max(1, len(parts)))

    def rows(batches: Iterator[Any]) -> Iterator[Any]:
        for i in _ids(batches):
            yield from _read_part(parts[i], topic, native_schema, mp, out_schema, nested)

    return ids.mapInArrow(rows, spark_schema(out_schema))


# --- the Python Data Source ------------------------------------------------------------


_DATASOURCE: Any = None


def _datasource_class() -> Any:
    global _DATASOURCE
    if _DATASOURCE is not None:
        return _DATASOURCE
    from pyspark.sql.datasource import DataSource, DataSourceReader, InputPartition

    class _Part(InputPartition):
        def __init__(self, path: str, start: Optional[str], end: Optional[str]):
            super().__init__((path, start, end))
            self.path, self.start, self.end = path, start, end

    class _Reader(DataSourceReader):
        def __init__(self, source: "PumalabDataSource"):
            self.source = source

        def partitions(self) -> List[Any]:
            topic = self.source._topic()
            size = int(self.source.options.get("split_bytes", 128 << 20))
            mp = self.source._msg_path()
            # A bag that lacks the topic has no partition (it adds no rows).
            return [_Part(p, lo, hi) for p in self.source._paths()
                    for lo, hi in json.loads(_look(p, topic, mp, False, size))["splits"]]

        def read(self, partition: Any) -> Iterator[Any]:
            s = self.source
            native = s._native_schema()
            yield from _read_part((partition.path, partition.start, partition.end), s._topic(), native,
                                  s._msg_path(), spark_arrow_schema(native, nested=s._nested()), s._nested())

    class PumalabDataSource(DataSource):
        """``spark.read.format("pumalab")``: options ``topic`` (required),
        ``path`` (``load``'s argument: a bag or a comma-separated list),
        ``msg_path`` (comma-separated), ``nested`` (``true``/``false``),
        ``split_bytes`` (as for :func:`read_bags`).
        One partition per bag (or per :func:`pumalab._dataset.splits`
        window; a bag that lacks the topic adds no rows); rows, names and
        types as :func:`read_bags`. The schema is derived on the driver
        from the bags' first batches."""

        @classmethod
        def name(cls) -> str:
            return "pumalab"

        def _paths(self) -> List[str]:
            raw = self.options.get("path") or self.options.get("paths")
            if not raw:
                raise ValueError("pumalab: give the bags: .load('a.mcap,b.mcap') or .option('path', ...)")
            # Spark runs a data source in its own Python workers: a relative
            # path is resolved against their working directory (the JVM's).
            return [os.path.abspath(p.strip()) for p in raw.split(",") if p.strip()]

        def _topic(self) -> str:
            t = self.options.get("topic")
            if not t:
                raise ValueError("pumalab: the option 'topic' is required (.option('topic', '/joint_states'))")
            return t

        def _msg_path(self) -> Optional[List[str]]:
            raw = self.options.get("msg_path")
            return [p for p in raw.split(",") if p] if raw else None

        def _nested(self) -> bool:
            return str(self.options.get("nested", "true")).lower() != "false"

        def _native_schema(self) -> Any:
            cached = getattr(self, "_schema_cache", None)
            if cached is None:
                ps, topic, mp = self._paths(), self._topic(), self._msg_path()
                found = [json.loads(_look(p, topic, mp, True, 1 << 62)) for p in ps]
                cached = _unify(found, topic, len(ps))
                self._schema_cache = cached
            return cached

        def schema(self) -> Any:
            return spark_schema(spark_arrow_schema(self._native_schema(), nested=self._nested()))

        def reader(self, schema: Any) -> Any:
            return _Reader(self)

    _DATASOURCE = PumalabDataSource
    return PumalabDataSource


def register(spark: Any) -> None:
    """Registers the ``pumalab`` Python Data Source with ``spark``
    (``spark.read.format("pumalab")``; needs pyspark >= 4.0)."""
    spark.dataSource.register(_datasource_class())


def __getattr__(name: str) -> Any:
    if name == "PumalabDataSource":
        return _datasource_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
