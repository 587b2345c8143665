"""pumalab on Dask: bags as a ``dask.dataframe.DataFrame``, and one
analysis row per bag.

- :func:`read_bags`: one topic of many logs (MCAP, ROS 1 ``.bag``, rosbag2
  bags and ``.db3`` alike) as a DataFrame with one partition per log, each
  message decoded into the columns of ``puma-analyze export``'s table of
  that topic, plus a ``source`` column (the log's path).
- :func:`analyze_bags`: one row per log, equal to ``puma-analyze analyze
  LOGS --table``'s row, one partition (and one task) per log, analyzed on
  one thread (as ``analyze --jobs N`` does).

Both go through ``dask.dataframe.from_map``, with a ``meta`` made from the
dataset's one schema (see :mod:`pumalab._dataset`: derived before any log
is read in full; a column a log lacks is null). The partitions and the
``meta`` are converted from Arrow alike: pandas' Arrow-backed dtypes
(``pandas.ArrowDtype``: ``uint64[pyarrow]``, ``double[pyarrow]``,
``string[pyarrow]``), so that a null keeps an integer column's type and
``meta`` always agrees with the data. pumalab's strings are Arrow
``string_view``; they are cast to ``string`` (values unchanged): pyarrow
has no ``take`` kernel for ``string_view``, which a ``groupby`` of such a
column needs (``ArrowNotImplementedError: array_take``).

Paths are what the workers see (a local disk, NFS, a FUSE mount): every
worker opens them itself, so pumalab must be installed where the workers
run.

Example (the tests run it on a fleet of runs in ``runs/``)::

    import glob
    from distributed import Client
    import pumalab.dask

    client = Client()                            # a local cluster, or Client("tcp://scheduler:8786")
    logs = sorted(glob.glob("runs/*.mcap"))

    js = pumalab.dask.read_bags(logs, "/joint_states")
    peak = js.groupby("source")["effort.q1"].max().compute()

    fleet = pumalab.dask.analyze_bags(logs).compute()   # one row per run, as `analyze --table`
    print(fleet.sort_values("rms_q1").tail(2)[["source", "rms_q1"]])
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import dask.dataframe as dd
import pandas as pd
import pyarrow as pa

from . import _dataset

__all__ = ["read_bags", "analyze_bags", "meta_of"]


def meta_of(schema: pa.Schema) -> pd.DataFrame:
    """The empty pandas DataFrame of ``schema``, converted as the partitions are."""
    return _dataset.pandas_of(schema.empty_table())


class _ReadLog:
    """One log's partition of a topic (a picklable callable for ``from_map``)."""

    def __init__(self, topic: str, schema: pa.Schema, msg_path: Optional[Sequence[str]], source: Optional[str]):
        self.topic, self.schema, self.msg_path, self.source = topic, schema, msg_path, source

    def __call__(self, log: _dataset.Input) -> pd.DataFrame:
        parts = list(_dataset.read_parts(log.open, self.topic, self.schema, None, None, self.msg_path, self.source,
                                         source=log.source))
        table = pa.concat_tables(parts) if parts else self.schema.empty_table()
        return _dataset.pandas_of(table)


class _AnalyzeLog:
    """One log's ``analyze --table`` row (a picklable callable for ``from_map``)."""

    def __init__(self, schema: pa.Schema, msg_path: Optional[Sequence[str]], flags: dict):
        self.schema, self.msg_path, self.flags = schema, msg_path, flags

    def __call__(self, log: _dataset.Input) -> pd.DataFrame:
        return _dataset.pandas_of(_dataset.fleet_row_of(log, self.schema, self.msg_path, **self.flags))


def read_bags(
    paths: Any,
    topic: str,
    *,
    msg_path: Optional[Sequence[Any]] = None,
    schema: Optional[pa.Schema] = None,
    source_column: Optional[str] = "source",
) -> dd.DataFrame:
    """One topic of ``paths`` as a Dask DataFrame, one partition per log.

    Args:
        paths: a log or a list of logs (``.mcap``, ``.bag``, ``.db3`` files
            or rosbag2 bag directories), as the workers see them.
        topic: the topic; its rows have the columns, names and values of
            ``export``'s table of it (types as pandas' ``ArrowDtype``).
        msg_path: directories of ``.msg`` definitions (``--msg-path``).
        schema: the ``pyarrow.Schema`` of the rows (without ``source``); by
            default the union over the logs (:func:`pumalab._dataset.topic_schema`).
        source_column: name of the last column, the log's path (``None``: none).
    """
    if not isinstance(topic, str):
        raise TypeError(f"topic must be a topic name (str), not {type(topic).__name__}")
    ps = _dataset.local_paths(paths)
    mp = _dataset.local_msg_path(msg_path)
    base = schema if schema is not None else _dataset.topic_schema([p.open for p in ps], topic, mp)
    if not isinstance(base, pa.Schema):
        raise TypeError(f"schema must be a pyarrow.Schema, not {type(base).__name__}")
    full = _dataset.source_schema(base, source_column)
    return dd.from_map(_ReadLog(topic, full, mp, source_column), ps, meta=meta_of(full),
                       label="pumalab-read-bags", enforce_metadata=False)


def analyze_bags(paths: Any, *, msg_path: Optional[Sequence[Any]] = None, **flags: Any) -> dd.DataFrame:
    """One row per log, equal to ``puma-analyze analyze LOGS --table``'s row
    (columns of :func:`pumalab._dataset.fleet_schema`: ``jointK`` columns for
    the largest joint count of the logs, null where a log has fewer), one
    partition per log. ``flags`` are ``analyze``'s (see :func:`pumalab.analyze`),
    the same for every log."""
    ps = _dataset.local_paths(paths)
    mp = _dataset.local_msg_path(msg_path)
    schema = _dataset.fleet_schema([p.open for p in ps], mp, **flags)
    return dd.from_map(_AnalyzeLog(schema, mp, dict(flags)), ps, meta=meta_of(schema),
                       label="pumalab-analyze-bags", enforce_metadata=False)
