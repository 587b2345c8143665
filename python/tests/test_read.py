"""``pumalab.read``, ``batches`` and ``messages`` against the command line
(owned by the core API's tests): every table of ``read`` equals ``export``'s
Parquet of that topic, for an MCAP recording, the same messages as a ROS 1
bag and as a rosbag2 ``.db3``, and a bag of service events; ``topics``,
``start`` and ``end`` select what ``cat --topic/--start/--end`` print;
``batches`` is ``read``'s table cut into bounded batches; ``messages`` is
``cat``'s lines; the tables go into polars, pyarrow, pandas and DuckDB as
they are, without copying the columns.
"""

from __future__ import annotations

import json
import re
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Dict, List

import pytest

import pumalab
from conftest import cli, cli_export, cli_json

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")


def normalized(t: Any) -> Any:
    """``t`` (anything pyarrow takes) as a pyarrow Table whose string and
    binary columns are plain ``string``/``binary``, one chunk per column."""
    t = pa.table(t)
    fields = []
    for f in t.schema:
        ty = f.type
        if ty in (pa.string_view(), pa.large_string()):
            ty = pa.string()
        elif ty in (pa.binary_view(), pa.large_binary()):
            ty = pa.binary()
        fields.append(pa.field(f.name, ty, f.nullable))
    return t.cast(pa.schema(fields)).combine_chunks()


def assert_same_table(got: Any, want: Any, what: str) -> None:
    """Same column names in order, types (string kinds normalized) and values
    (NaN equal to NaN)."""
    g, w = normalized(got), normalized(want)
    assert g.column_names == w.column_names, f"{what}: columns differ"
    assert g.schema.types == w.schema.types, f"{what}: types differ: {g.schema} vs {w.schema}"
    assert g.num_rows == w.num_rows, f"{what}: {g.num_rows} rows, expected {w.num_rows}"
    for name in g.column_names:
        a, b = g.column(name), w.column(name)
        if not a.equals(b):
            # Arrow's equality has NaN != NaN; compare as Python values.
            la, lb = a.to_pylist(), b.to_pylist()
            same = all(x == y or (x != x and y != y) for x, y in zip(la, lb))
            assert same, f"{what}: column {name} differs"


def _export(bins: Dict[str, Path], log: Path, tmp: Path) -> Dict[str, Path]:
    return cli_export(bins, log, tmp / f"export_{log.name}")


@pytest.fixture(scope="module")
def exports(bins: Dict[str, Path], formats: Dict[str, Path], service_bag: Path,
            tmp_path_factory: pytest.TempPathFactory) -> Dict[str, Dict[str, Path]]:
    """``export``'s Parquet files of each input: kind -> topic -> file."""
    d = tmp_path_factory.mktemp("exports")
    inputs = dict(formats, services=service_bag)
    return {k: _export(bins, p, d) for k, p in inputs.items()}


@pytest.mark.parametrize("kind", ["mcap", "ros1", "db3", "services"])
def test_read_equals_export(kind: str, formats: Dict[str, Path], service_bag: Path,
                            exports: Dict[str, Dict[str, Path]]) -> None:
    path = service_bag if kind == "services" else formats[kind]
    tables = pumalab.read(path)
    want = exports[kind]
    assert isinstance(tables, dict) and isinstance(tables, pumalab.Tables)
    assert list(tables) == sorted(tables) or set(tables) == set(want)
    assert set(tables) == set(want), f"{kind}: topics {sorted(tables)} vs export's {sorted(want)}"
    assert len(want) >= 4
    for topic, t in tables.items():
        assert isinstance(t, pumalab.Table)
        assert t.topic == topic
        assert t.num_rows == len(t) > 0
        assert_same_table(t, pq.read_table(want[topic]), f"{kind} {topic}")
        assert t.column_names == pq.read_schema(want[topic]).names
    if kind == "services":
        # The service events are there, typed.
        ev = normalized(tables["/add_two_ints/_service_event"])
        assert "request.0.a" in ev.column_names and ev.schema.field("request.0.a").type == pa.int64()
        # The topic whose schema does not parse has no table and a warning
        # (as export's --json says).
        assert "/bad/_service_event" not in tables
        assert any("/bad/_service_event" in w for w in tables.warnings)
    else:
        assert tables.partial is False and tables.warnings == []


def test_formats_give_the_same_joint_values(formats: Dict[str, Path]) -> None:
    """The same messages in three formats: the same joint positions."""
    cols = ["log_time_ns", "position.q1", "position.q2", "position.q3", "velocity.q1", "effort.q3"]
    ref = normalized(pumalab.read(formats["mcap"], "/joint_states")["/joint_states"]).select(cols)
    for kind in ("ros1", "db3"):
        got = normalized(pumalab.read(formats[kind], "/joint_states")["/joint_states"]).select(cols)
        assert got.equals(ref), kind


def cat_lines(bins: Dict[str, Path], path: Path, *args: Any) -> List[Dict[str, Any]]:
    r = cli(bins, "cat", path, *args, check=False)
    assert r.returncode in (0, 4), r.stderr
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()]


_HEAD = re.compile(r'^\{"log_time":(\d+),"topic":"([^"]*)"')


def cat_times(bins: Dict[str, Path], path: Path, *args: Any) -> Dict[str, List[int]]:
    """``cat ARGS`` 's log times by topic (read off each line's start)."""
    r = cli(bins, "cat", path, *args, check=False)
    assert r.returncode in (0, 4), r.stderr
    out: Dict[str, List[int]] = {}
    for line in r.stdout.splitlines():
        m = _HEAD.match(line)
        assert m, line[:200]
        out.setdefault(m.group(2), []).append(int(m.group(1)))
    return out


def test_topics_subset(recording: Path, exports: Dict[str, Dict[str, Path]]) -> None:
    tables = pumalab.read(recording, topics=["/tf", "/joint_states"])
    assert set(tables) == {"/tf", "/joint_states"}
    one = pumalab.read(recording, "/clock")
    assert list(one) == ["/clock"]
    assert_same_table(one["/clock"], pq.read_table(exports["mcap"]["/clock"]), "/clock")
    assert_same_table(tables["/tf"], pq.read_table(exports["mcap"]["/tf"]), "/tf")


def _rfc3339(ns: int) -> str:
    s, frac = divmod(ns, 1_000_000_000)
    return datetime.fromtimestamp(s, timezone.utc).strftime("%Y-%m-%dT%H:%M:%S") + f".{frac:09d}Z"


def test_start_end_as_cat_takes_them(bins: Dict[str, Path], recording: Path) -> None:
    t0 = int(cli_json(bins, "info", "--json", recording)["start"]["ns"])
    dt = datetime.fromtimestamp(t0 // 1_000_000_000, timezone.utc) + timedelta(
        microseconds=(t0 % 1_000_000_000) // 1000 + 700_000)
    unix = (t0 + 1_250_000_000) / 1e9
    cases = [
        # (start, end, the texts given to cat)
        (0.5, 1.25, "0.5", "1.25"),
        (1, None, "1", None),
        (None, 0.3, None, "0.3"),
        (unix, None, repr(unix), None),
        (_rfc3339(t0 + 400_000_123), _rfc3339(t0 + 1_600_000_000),
         _rfc3339(t0 + 400_000_123), _rfc3339(t0 + 1_600_000_000)),
        (dt, None, dt.isoformat(), None),
    ]
    for start, end, cs, ce in cases:
        args: List[Any] = []
        if cs is not None:
            args += ["--start", cs]
        if ce is not None:
            args += ["--end", ce]
        want = cat_times(bins, recording, *args)
        got = pumalab.read(recording, start=start, end=end)
        got_times = {t: pa.table(tab).column("log_time_ns").to_pylist() for t, tab in got.items()}
        assert {t: len(v) for t, v in got_times.items()} == {t: len(v) for t, v in want.items()}, (start, end)
        for t, v in want.items():
            assert sorted(got_times[t]) == sorted(v), (start, end, t)
        total = sum(len(v) for v in want.values())
        assert 0 < total < 14311, (start, end, total)
    # batches and messages take the same window.
    lines = cat_lines(bins, recording, "--topic", "/joint_states", "--start", "0.5", "--end", "1.25")
    b = list(pumalab.batches(recording, "/joint_states", batch_rows=100, start=0.5, end=1.25))
    assert sum(x.num_rows for x in b) == len(lines)
    m = list(pumalab.messages(recording, "/joint_states", start=0.5, end=1.25))
    assert m == lines


@pytest.mark.parametrize("n", [1, 7, 300, 65536])
def test_batches_concatenated_equal_read(recording: Path, n: int) -> None:
    topic = "/tf" if n == 1 else "/joint_states"
    whole = pumalab.read(recording, topic)[topic]
    parts = list(pumalab.batches(recording, topic, batch_rows=n))
    assert parts, topic
    assert all(0 < p.num_rows <= n for p in parts), [p.num_rows for p in parts]
    assert sum(p.num_rows for p in parts) == whole.num_rows
    if n < whole.num_rows:
        assert len(parts) == -(-whole.num_rows // n)
    cat = pa.concat_tables([pa.table(p) for p in parts])
    assert_same_table(cat, whole, f"batches({n})")


def test_batches_reader_and_status(recording: Path) -> None:
    b = pumalab.batches(recording, "/ee_pose", batch_rows=500)
    assert b.partial is None
    reader = b.to_arrow_reader()
    t = reader.read_all()
    assert t.num_rows == 2001
    assert b.partial is False and b.warnings == []
    assert_same_table(t, pumalab.read(recording, "/ee_pose")["/ee_pose"], "to_arrow_reader")


@pytest.mark.parametrize("kind", ["mcap", "ros1", "db3"])
def test_messages_equal_cat(bins: Dict[str, Path], formats: Dict[str, Path], kind: str) -> None:
    path = formats[kind]
    if kind == "mcap":
        # Every message (the others: a few topics, to keep the suite quick).
        want = cat_lines(bins, path)
        got = list(pumalab.messages(path))
        assert len(got) == len(want) == 14311
        assert got == want
    topics = ["/tf", "/clock", "/joint_states"]
    sub = list(pumalab.messages(path, topics))
    assert len(sub) == 2303
    assert sub == cat_lines(bins, path, *[a for t in topics for a in ("--topic", t)])


def test_messages_of_service_events_equal_cat(bins: Dict[str, Path], service_bag: Path) -> None:
    it = pumalab.messages(service_bag)
    with pytest.warns(pumalab.PartialLogWarning, match="/bad/_service_event") as w:
        got = list(it)
    assert len(w) == 1
    for text in it.warnings:
        assert text in str(w[0].message)
    assert got == cat_lines(bins, service_bag)
    # cat exits 4 (a topic whose messages do not decode): partial, and said.
    assert it.partial is True
    assert any("/bad/_service_event" in w for w in it.warnings)


def test_engines_take_the_table(recording: Path) -> None:
    pl = pytest.importorskip("polars")
    duckdb = pytest.importorskip("duckdb")
    t = pumalab.read(recording, "/joint_states")["/joint_states"]
    a = pa.table(t)
    df = pl.DataFrame(t)
    pdf = t.to_pandas()
    assert a.num_rows == df.height == len(pdf) == t.num_rows == 2001
    assert a.column_names == df.columns == list(pdf.columns) == t.column_names
    assert pl.from_arrow(a).equals(df)
    assert t.to_polars().equals(df)
    assert t.to_arrow().equals(a)
    q = a.column("position.q1").to_pylist()
    assert df["position.q1"].to_list() == q == pdf["position.q1"].tolist()
    (n, s), = duckdb.sql('select count(*), sum("position.q1") from t').fetchall()
    assert n == 2001
    assert s == pytest.approx(sum(q), rel=1e-12)
    # Strings are string_view (polars' own layout).
    assert a.schema.field("header.frame_id").type == pa.string_view()
    assert "pumalab.Table '/joint_states': 2001 rows" in repr(t)


def test_the_columns_are_not_copied(recording: Path) -> None:
    """Two exports of the same table hand over the same buffers, and polars'
    column is pyarrow's memory: nothing is copied on the way."""
    pl = pytest.importorskip("polars")
    np = pytest.importorskip("numpy")
    t = pumalab.read(recording, "/joint_states")["/joint_states"]
    col = "position.q1"
    a1, a2 = pa.table(t), pa.table(t)
    c1, c2 = a1.column(col), a2.column(col)
    assert c1.num_chunks == c2.num_chunks >= 1
    for x, y in zip(c1.chunks, c2.chunks):
        assert x.buffers()[1].address == y.buffers()[1].address
    n1 = c1.chunk(0).to_numpy(zero_copy_only=True)
    n2 = pl.DataFrame(t)[col].to_numpy()
    if c1.num_chunks == 1:
        assert np.shares_memory(n1, n2)
