"""pumalab on Ray Data: bags as a typed ``ray.data.Dataset``, and one
analysis row per bag.

- :func:`read_bags`: one topic of many logs (MCAP, ROS 1 ``.bag``, rosbag2
  bags and ``.db3`` alike) as a Dataset whose blocks are ``pyarrow`` tables,
  each message decoded into the columns of ``puma-analyze export``'s table
  of that topic, plus a ``source`` column (the log's path). It reads through
  a ``ray.data.Datasource`` (:class:`BagDatasource`): one read task per
  log, and a large MCAP file split into several read tasks by time windows
  (one per ``target_bytes`` of the file, at most one per chunk; each
  message is in exactly one window).
- :func:`analyze_bags`: one row per log, equal to ``puma-analyze analyze
  LOGS --table``'s row, each log analyzed in its own task on one thread
  (as ``analyze --jobs N`` does).

Every block of a Dataset has one schema, derived before any log is read
in full (see :mod:`pumalab._dataset`): a column that a log lacks is null.
Strings are Arrow ``string`` columns: pumalab's tables hold
``string_view``, which Ray's blocks carry but ``Dataset.to_pandas()`` does
not take (pandas' ``ArrowDtype`` of ``string_view`` has no scalar type), so
the blocks are cast to ``string`` (values unchanged).

Column names hold dots (``position.q1``, as ``export`` names them): Ray's
string expressions (``filter(expr="...")``) read a dot as an attribute, so
name such a column with ``ray.data.expressions.col("position.q1")``;
``select_columns``, ``sort`` and ``max`` take them as they are.

Paths are what the workers see (a local disk, NFS, a FUSE mount): every
worker opens them itself, so pumalab must be installed where the workers
run (``runtime_env={"pip": ["pumalab"]}`` or the cluster's image).

Example (the tests run it on a fleet of runs in ``runs/``)::

    import glob
    import ray
    import pumalab.ray
    from ray.data.expressions import col

    ray.init()                                   # or ray.init(address="auto") on a cluster
    logs = sorted(glob.glob("runs/*.mcap"))

    js = pumalab.ray.read_bags(logs, "/joint_states")
    print(js.schema())                           # log_time_ns, t_s, ..., position.q1, ..., source
    peak = js.max("effort.q1")                   # over every run
    fast = js.filter(expr=col("velocity.q3") > 0.7).count()   # col(): names hold dots

    fleet = pumalab.ray.analyze_bags(logs).to_pandas()   # one row per run, as `analyze --table`
    print(fleet.nlargest(2, "rms_q1")[["source", "rms_q1"]])
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Optional, Sequence

import pyarrow as pa
import ray.data
from ray.data.block import BlockMetadata
from ray.data.datasource import Datasource, ReadTask

from . import _dataset

__all__ = ["read_bags", "analyze_bags", "BagDatasource", "FleetDatasource"]

#: Bytes of a file per read task, by default (a larger MCAP file is split).
TARGET_BYTES: int = 128 << 20


def _row_bytes(schema: pa.Schema) -> int:
    """A row's in-memory size estimate (bytes): 8 a number, 24 a string."""
    n = 0
    for f in schema:
        n += f.type.byte_width if pa.types.is_primitive(f.type) and f.type.bit_width >= 8 else 24
    return max(n, 1)


class BagDatasource(Datasource):
    """One topic of many logs as typed Arrow blocks (a ``ray.data.Datasource``).

    A read task per log, or per time window of a log larger than
    ``target_bytes`` (MCAP files with chunks: :func:`pumalab._dataset.splits`).
    Each task yields ``pyarrow`` tables of ``schema`` of up to
    :data:`pumalab.BATCH_ROWS` rows.
    """

    def __init__(self, paths: Any, topic: str, *, msg_path: Optional[Sequence[Any]] = None,
                 schema: Optional[pa.Schema] = None, target_bytes: int = TARGET_BYTES,
                 source_column: Optional[str] = "source"):
        super().__init__()
        if not isinstance(topic, str):
            raise TypeError(f"topic must be a topic name (str), not {type(topic).__name__}")
        if isinstance(target_bytes, bool) or not isinstance(target_bytes, int) or target_bytes < 1:
            raise ValueError(f"target_bytes: {target_bytes!r} is not a positive number of bytes")
        self._paths = _dataset.local_paths(paths)
        self._topic = topic
        self._msg_path = _dataset.local_msg_path(msg_path)
        base = schema if schema is not None else _dataset.topic_schema([p.open for p in self._paths], topic,
                                                                      self._msg_path)
        if not isinstance(base, pa.Schema):
            raise TypeError(f"schema must be a pyarrow.Schema, not {type(base).__name__}")
        self._source_column = source_column
        self._schema = _dataset.no_views(_dataset.source_schema(base, source_column))
        self._target = target_bytes
        self._row_bytes = _row_bytes(self._schema)
        # (log, start, end, estimated rows), planned once on the driver. The
        # summary's count is only an estimate of the rows (a message that
        # does not decode has none, a window holds a share of them), so the
        # metadata leaves num_rows out: Ray's count() would trust it.
        self._parts: List[tuple] = []
        for log in self._paths:
            windows = _dataset.splits(log.open, topic, target_bytes)
            rows = _dataset.topic_rows(log.open, topic)
            for start, end in windows:
                self._parts.append((log, start, end, None if rows is None else rows // len(windows)))

    @property
    def schema(self) -> pa.Schema:
        """The Dataset's schema (every block's)."""
        return self._schema

    def get_name(self) -> str:
        return "PumalabBags"

    def estimate_inmemory_data_size(self) -> Optional[int]:
        total = 0
        for _log, _s, _e, rows in self._parts:
            if rows is None:
                return None
            total += rows * self._row_bytes
        return total

    def get_read_tasks(self, parallelism: int, per_task_row_limit: Optional[int] = None,
                       data_context: Any = None) -> List[ReadTask]:
        topic, schema, msg_path, source = self._topic, self._schema, self._msg_path, self._source_column
        tasks = []
        for log, start, end, estimate in self._parts:

            def read(log: _dataset.Input = log, start: Optional[str] = start,
                     end: Optional[str] = end) -> Iterable[pa.Table]:
                yield from _dataset.read_parts(log.open, topic, schema, start, end, msg_path, source,
                                               source=log.source)

            meta = BlockMetadata(
                num_rows=None,
                size_bytes=None if estimate is None else estimate * self._row_bytes,
                input_files=[log.open],
                exec_stats=None,
            )
            tasks.append(ReadTask(read, meta, schema=schema, per_task_row_limit=per_task_row_limit))
        return tasks


class FleetDatasource(Datasource):
    """One ``analyze --table`` row per log (a ``ray.data.Datasource``): a
    read task per log, analyzed on one thread."""

    def __init__(self, paths: Any, *, msg_path: Optional[Sequence[Any]] = None, **flags: Any):
        super().__init__()
        self._paths = _dataset.local_paths(paths)
        self._msg_path = _dataset.local_msg_path(msg_path)
        self._flags = flags
        self._schema = _dataset.no_views(_dataset.fleet_schema([p.open for p in self._paths], self._msg_path, **flags))

    @property
    def schema(self) -> pa.Schema:
        return self._schema

    def get_name(self) -> str:
        return "PumalabFleet"

    def estimate_inmemory_data_size(self) -> Optional[int]:
        return len(self._paths) * _row_bytes(self._schema)

    def get_read_tasks(self, parallelism: int, per_task_row_limit: Optional[int] = None,
                       data_context: Any = None) -> List[ReadTask]:
        schema, msg_path, flags = self._schema, self._msg_path, self._flags
        tasks = []
        for log in self._paths:

            def read(log: _dataset.Input = log) -> Iterable[pa.Table]:
                return [_dataset.fleet_row_of(log, schema, msg_path, **flags)]

            meta = BlockMetadata(num_rows=1, size_bytes=_row_bytes(schema), input_files=[log.open], exec_stats=None)
            tasks.append(ReadTask(read, meta, schema=schema, per_task_row_limit=per_task_row_limit))
        return tasks


def read_bags(
    paths: Any,
    topic: str,
    *,
    msg_path: Optional[Sequence[Any]] = None,
    schema: Optional[pa.Schema] = None,
    target_bytes: int = TARGET_BYTES,
    override_num_blocks: Optional[int] = None,
    source_column: Optional[str] = "source",
    ray_remote_args: Optional[Dict[str, Any]] = None,
) -> "ray.data.Dataset":
    """One topic of ``paths`` as a ``ray.data.Dataset`` of typed Arrow blocks.

    Args:
        paths: a log or a list of logs (``.mcap``, ``.bag``, ``.db3`` files
            or rosbag2 bag directories), as the workers see them.
        topic: the topic; its rows have the columns, names, types and values
            of ``export``'s table of it.
        msg_path: directories of ``.msg`` definitions (``--msg-path``).
        schema: the Dataset's ``pyarrow.Schema`` (without ``source``); by
            default the union over the logs (:func:`pumalab._dataset.topic_schema`).
            Each log's table is conformed to it: a missing column is null,
            a column not in it is dropped.
        target_bytes: bytes of a file per read task; a larger MCAP file is
            split into time windows (at most one per chunk).
        override_num_blocks: passed to ``ray.data.read_datasource``.
        source_column: name of the last column, the log's path (``None``: none).
        ray_remote_args: for the read tasks (``num_cpus``, ``memory``...).
    """
    ds = BagDatasource(paths, topic, msg_path=msg_path, schema=schema, target_bytes=target_bytes,
                       source_column=source_column)
    return ray.data.read_datasource(ds, override_num_blocks=override_num_blocks,
                                    ray_remote_args=ray_remote_args or {})


def analyze_bags(paths: Any, *, msg_path: Optional[Sequence[Any]] = None,
                 ray_remote_args: Optional[Dict[str, Any]] = None, **flags: Any) -> "ray.data.Dataset":
    """One row per log, equal to ``puma-analyze analyze LOGS --table``'s row
    (columns of :func:`pumalab._dataset.fleet_schema`: ``jointK`` columns for
    the largest joint count of the logs, null where a log has fewer).

    Each log is analyzed in its own read task, on one thread. ``flags`` are
    ``analyze``'s (see :func:`pumalab.analyze`), the same for every log.
    """
    ds = FleetDatasource(paths, msg_path=msg_path, **flags)
    return ray.data.read_datasource(ds, ray_remote_args=ray_remote_args or {})
