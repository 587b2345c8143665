"""Tests of :mod:`pumalab.spark` on a real ``local[2]`` Spark session
(started once for the module), against the ``puma-analyze`` binary:
``analyze_bags`` gives the rows of ``analyze DIR --table``, ``read_bags``
and the ``pumalab`` Python Data Source the rows of ``export``, Spark SQL
reads the nested columns as written, the README's Spark block runs on a
table ``analyze`` writes, and a missing bag fails the job naming it. The
nesting and the unsigned mapping are also tested on plain pyarrow tables.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path
from typing import Any, Dict, Iterator, List

import pytest

from conftest import cli, cli_export, need, which_java

pytestmark = pytest.mark.filterwarnings("ignore:PySpark does not yet fully support pandas:FutureWarning")

README = Path(__file__).resolve().parents[2] / "README.md"
SECTION = "## Fleet-scale analysis"


def _readme_blocks(heading: str) -> List[tuple]:
    """The fenced blocks of the README's level-2 section ``heading``, as
    (info string, body): the same parse as ``analysis/tests/readme.rs``."""
    lines = README.read_text().splitlines()
    start = next(i for i, l in enumerate(lines) if l.rstrip() == heading)
    out, open_ = [], None
    for line in lines[start + 1:]:
        if open_ is None:
            if line.startswith("## "):
                break
            if line.startswith("```"):
                open_ = (line[3:].strip(), [])
        elif line.rstrip() == "```":
            out.append((open_[0], "\n".join(open_[1]) + "\n"))
            open_ = None
        else:
            open_[1].append(line)
    assert open_ is None, f"README.md: a block of {heading!r} is not closed"
    return out


@pytest.fixture(scope="module")
def pa() -> Any:
    return need("pyarrow")


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The Spark JVM's working directory (relative paths in the README's block resolve here)."""
    return tmp_path_factory.mktemp("spark")


@pytest.fixture(scope="module")
def spark(work: Path) -> Iterator[Any]:
    """One ``local[2]`` session for the module, whose Python workers run
    this interpreter and see this package (PYSPARK_PYTHON, PYTHONPATH)."""
    need("pyspark")
    if not which_java():
        msg = "java is not installed (Spark needs Java 17)"
        if os.environ.get("PUMALAB_REQUIRE_PY") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    from pyspark.sql import SparkSession

    import pumalab

    package_root = str(Path(pumalab.__file__).resolve().parents[1])
    pythonpath = os.pathsep.join([package_root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    saved = {k: os.environ.get(k) for k in ("PYSPARK_PYTHON", "PYSPARK_DRIVER_PYTHON", "PYTHONPATH")}
    os.environ["PYSPARK_PYTHON"] = sys.executable
    os.environ["PYSPARK_DRIVER_PYTHON"] = sys.executable
    os.environ["PYTHONPATH"] = pythonpath
    cwd = os.getcwd()
    os.chdir(work)  # the JVM keeps the directory it started in
    try:
        session = (
            SparkSession.builder.master("local[2]")
            .appName("pumalab-tests")
            .config("spark.ui.enabled", "false")
            .config("spark.sql.shuffle.partitions", "2")
            .config("spark.default.parallelism", "2")
            .config("spark.executorEnv.PYTHONPATH", pythonpath)
            .config("spark.python.worker.reuse", "true")
            .config("spark.ui.showConsoleProgress", "false")
            .config("spark.driver.memory", "1g")
            # A short-lived JVM on 2 busy cores: C1 only and the serial GC start
            # it and run these small jobs about a third faster (measured here).
            .config("spark.driver.extraJavaOptions", "-XX:TieredStopAtLevel=1 -XX:+UseSerialGC")
            .getOrCreate()
        )
    finally:
        os.chdir(cwd)
    session.sparkContext.setLogLevel("ERROR")
    try:
        yield session
    finally:
        session.stop()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# --- without Spark: nesting and the unsigned mapping -------------------------------------


def test_nest_makes_structs_and_arrays_and_keeps_clashes_flat(pa: Any) -> None:
    from pumalab.spark import nest, nest_schema

    t = pa.table({
        "log_time_ns": pa.array([1, 2], pa.uint64()),
        "header.stamp.sec": pa.array([3, 4], pa.int64()),
        "header.frame_id": pa.array(["a", None], pa.string_view()),
        "name.0": ["q1", "q1"],
        "name.1": ["q2", None],
        "position.q1": [0.5, 1.5],
        "odd.0": [1.0, 2.0],
        "odd.2": [3.0, 4.0],
        "x": [7, 8],
        "x.y": [9, 10],
    })
    n = nest(t)
    assert n.schema == nest_schema(t.schema)
    assert n.column_names == ["log_time_ns", "header", "name", "position", "odd", "x", "x.y"]
    rows = n.to_pylist()
    assert rows[0]["header"] == {"stamp": {"sec": 3}, "frame_id": "a"}
    assert rows[1]["header"]["frame_id"] is None
    assert rows[0]["name"] == ["q1", "q2"] and rows[1]["name"] == ["q1", None]
    assert rows[1]["position"] == {"q1": 1.5}
    assert rows[0]["odd"] == {"0": 1.0, "2": 3.0}  # not 0..n-1: a struct
    assert rows[1]["x"] == 8 and rows[1]["x.y"] == 10  # a clash stays flat


def test_unsigned_columns_map_to_signed_and_uint64_is_checked(pa: Any) -> None:
    from pumalab.spark import spark_arrow_type, to_spark_arrow

    assert spark_arrow_type(pa.uint8()) == pa.int16()
    assert spark_arrow_type(pa.uint16()) == pa.int32()
    assert spark_arrow_type(pa.uint32()) == pa.int64()
    assert spark_arrow_type(pa.uint64()) == pa.int64()
    assert spark_arrow_type(pa.struct([("a", pa.uint64()), ("b", pa.string_view())])) == pa.struct(
        [("a", pa.int64()), ("b", pa.string())])
    ok = to_spark_arrow(pa.table({"n.a": pa.array([2**63 - 1], pa.uint64())}))
    assert ok.to_pylist() == [{"n": {"a": 2**63 - 1}}]
    with pytest.raises(OverflowError, match="'big'.*bag.mcap|bag.mcap.*'big'"):
        to_spark_arrow(pa.table({"big": pa.array([2**63], pa.uint64())}), "bag.mcap")


# --- on the cluster ----------------------------------------------------------------------------


def _to_pandas(table: Any) -> Any:
    return table.to_pandas().sort_values("source").reset_index(drop=True)


def test_analyze_bags_equals_the_cli_table(bins: Dict[str, Path], spark: Any, fleet: List[Path], tmp_path: Path, pa: Any) -> None:
    import pandas
    import pyarrow.parquet as pq
    from pyspark.sql.types import LongType

    from pumalab.spark import analyze_bags, spark_arrow_schema, to_spark_arrow

    out = tmp_path / "t.parquet"
    cli(bins, "analyze", fleet[0].parent, "--table", out)
    want = to_spark_arrow(pq.read_table(out), nested=False)

    df = analyze_bags(spark, [str(p) for p in fleet], partitions=2, discover="cluster")
    assert df.columns == want.column_names
    assert df.schema["start_ns"].dataType == LongType() and df.schema["violations"].dataType == LongType()
    got = df.toArrow()
    assert got.num_rows == len(fleet)
    assert got.schema.names == spark_arrow_schema(want.schema, nested=False).names
    pandas.testing.assert_frame_equal(_to_pandas(got), _to_pandas(want.cast(got.schema)), check_exact=True)


def test_read_bags_and_the_data_source_equal_export(bins: Dict[str, Path], spark: Any, fleet: List[Path], tmp_path: Path, pa: Any) -> None:
    import pyarrow.parquet as pq

    from pumalab.spark import read_bags, register, to_spark_arrow

    topic = "/joint_states"
    flat = [pq.read_table(cli_export(bins, p, tmp_path / p.stem, topic)[topic]) for p in fleet]
    want = to_spark_arrow(pa.concat_tables(flat, promote_options="permissive"))

    df = read_bags(spark, [str(p) for p in fleet], topic)  # looked up on the driver
    got = df.toArrow()
    assert got.schema.names == want.schema.names
    assert got.num_rows == want.num_rows > 0
    assert got.to_pylist() == want.to_pylist()

    # Spark SQL reads the nested names as export's flat columns, written plainly.
    df.createOrReplaceTempView("js")
    sql = spark.sql("SELECT header.stamp.sec, header.stamp.nanosec, position.q1, effort.q3, name[0], t_s FROM js").collect()
    flat_all = pa.concat_tables(flat, promote_options="permissive")
    cols = ["header.stamp.sec", "header.stamp.nanosec", "position.q1", "effort.q3", "name.0", "t_s"]
    assert [tuple(r) for r in sql] == list(zip(*(flat_all.column(c).to_pylist() for c in cols)))

    register(spark)
    ds = spark.read.format("pumalab").option("topic", topic).load(",".join(str(p) for p in fleet))
    assert ds.rdd.getNumPartitions() == len(fleet)  # one per bag (these are small)
    assert ds.schema == df.schema
    assert ds.toArrow().to_pylist() == want.to_pylist()

    # A bag without the topic adds no rows (and no partition).
    import pumalab

    no_js = tmp_path / "no_joint_states.mcap"
    pumalab.convert(fleet[0], no_js, ["/clock", "/tf"])
    mixed = read_bags(spark, [str(no_js), str(fleet[0])], topic)
    assert mixed.toArrow().to_pylist() == to_spark_arrow(flat[0]).to_pylist()
    ds = spark.read.format("pumalab").option("topic", topic).load(f"{no_js},{fleet[0]}")
    assert ds.rdd.getNumPartitions() == 1
    with pytest.raises(pumalab.TopicNotFoundError, match="not in any of the 1 bag"):
        read_bags(spark, [str(no_js)], topic)

    # A file larger than split_bytes is read in time windows, one task each,
    # and every message is in exactly one of them.
    from pumalab._dataset import splits

    big, size = fleet[2], fleet[2].stat().st_size // 3
    windows = splits(big, topic, size)
    assert len(windows) > 1, windows
    # A given schema is the columns (one the bag lacks is null, nested too).
    given = flat[2].schema.append(pa.field("extra.flag", pa.uint8()))
    one = to_spark_arrow(flat[2].append_column("extra.flag", pa.nulls(flat[2].num_rows, pa.uint8()))).to_pylist()
    split = read_bags(spark, [str(big)], topic, split_bytes=size, schema=given)
    assert split.rdd.getNumPartitions() == len(windows)
    assert split.schema["extra"].dataType.simpleString() == "struct<flag:smallint>"
    assert split.toArrow().to_pylist() == one
    ds = spark.read.format("pumalab").option("topic", topic).option("split_bytes", str(size)).load(str(big))
    assert ds.rdd.getNumPartitions() == len(windows)  # its windows are read as read_bags' are


def test_the_readme_spark_block_runs_on_a_table_that_analyze_writes(bins: Dict[str, Path], spark: Any, fleet: List[Path],
                                                                    work: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = [body for info, body in _readme_blocks(SECTION) if info == "python" and "pyspark" in body]
    assert len(blocks) == 1, f"README.md's {SECTION!r} must hold one ```python block with pyspark: {blocks}"
    (work / "tables").mkdir(exist_ok=True)
    # The sh block's command, on the fleet's runs.
    cli(bins, "analyze", fleet[0].parent, "--table", work / "tables" / "2024-05-01.parquet")
    monkeypatch.chdir(work)
    ns: Dict[str, Any] = {}
    exec(compile(blocks[0], "README.md (Spark)", "exec"), ns)
    worst, per_controller = ns.get("worst"), ns.get("per_controller")
    assert worst and per_controller, f"the README's Spark block left worst={worst!r}, per_controller={per_controller!r}"
    assert len(worst) == len(fleet)
    assert [r["rms_q1"] for r in worst] == sorted((r["rms_q1"] for r in worst), reverse=True)
    assert sum(r["runs"] for r in per_controller) == len(fleet)


def test_a_missing_bag_fails_the_job_naming_it(bins: Dict[str, Path], spark: Any, fleet: List[Path], tmp_path: Path) -> None:
    from pumalab.spark import analyze_bags, read_bags

    missing = tmp_path / "no_such_run.mcap"
    with pytest.raises(Exception, match=re.escape(str(missing))):
        analyze_bags(spark, [str(fleet[0]), str(missing)]).collect()
    with pytest.raises(Exception, match=re.escape(str(missing))):
        read_bags(spark, [str(missing)], "/joint_states").collect()
    with pytest.raises(TypeError, match="bogus"):
        analyze_bags(spark, [str(fleet[0])], bogus=1)


def test_a_missing_bag_error_says_its_cause_once(tmp_path: Path) -> None:
    import pumalab

    missing = tmp_path / "no_such_run.mcap"
    with pytest.raises(pumalab.LogNotFoundError) as e:
        pumalab.info(missing)
    assert str(e.value).count("os error 2") == 1, str(e.value)


def test_the_readme_engine_example_runs(bins: Dict[str, Path], spark: Any, fleet: List[Path], work: Path,
                                        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, pa: Any) -> None:
    """README.md's "### On Spark" example (section "## Python on clusters")
    runs as written on the fleet in ``runs/`` (``getOrCreate()`` joins the
    module's session), and its results are the CLI's."""
    blocks = [body for info, body in _readme_blocks("## Python on clusters")
              if info == "python" and "pumalab.spark" in body]
    assert len(blocks) == 1, blocks
    (tmp_path / "runs").symlink_to(fleet[0].parent, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    ns: Dict[str, Any] = {}
    exec(compile(blocks[0], "README.md (On Spark)", "exec"), ns)
    # One row per bag; every message of /joint_states of every bag (the
    # recordings decode whole: info's count is export's rows).
    assert ns["runs"].count() == len(fleet)
    rows = 0
    for f in fleet:
        topics = json.loads(cli(bins, "info", f, "--json").stdout)["topics"]
        rows += next(t["count"] for t in topics if t["topic"] == "/joint_states")
    assert ns["js"].count() == rows
    assert ns["df"].count() == rows
