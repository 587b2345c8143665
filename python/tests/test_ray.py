"""pumalab.ray on a real local Ray cluster (``ray.init(num_cpus=2)``, started
once for the module): its Datasets equal the CLI's outputs on the same bags
(``export``'s Parquet, ``analyze --table``'s Parquet)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List

import pytest

from conftest import cli, export_concat, need


@pytest.fixture(scope="module")
def ray_cluster() -> Any:
    ray = need("ray")
    # Workers are fresh processes started from this one's environment, so
    # they import the same pumalab (PYTHONPATH included): no runtime_env,
    # which would start a dedicated worker per task.
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    ctx = ray.data.DataContext.get_current()
    ctx.enable_progress_bars = False
    ctx.print_on_execution_start = False
    yield ray
    ray.shutdown()


def _arrow(ray: Any, ds: Any) -> Any:
    """A Dataset's blocks, checked to share its schema, as one pyarrow Table."""
    import pyarrow as pa

    blocks = ray.get(ds.to_arrow_refs())
    schema = ds.schema().base_schema
    for b in blocks:
        assert b.schema == schema, f"a block's schema differs from the Dataset's:\n{b.schema}\n{schema}"
    return pa.concat_tables(blocks) if blocks else schema.empty_table()


def _sorted(t: Any, *keys: str) -> Any:
    return t.sort_by([(k, "ascending") for k in keys])


def test_read_bags_equals_export_of_each_bag(ray_cluster: Any, bins: Dict[str, Path], fleet: List[Path],
                                             tmp_path: Path) -> None:
    import pumalab.ray

    ds = pumalab.ray.read_bags(fleet, "/joint_states")
    assert len(pumalab.ray.BagDatasource(fleet, "/joint_states").get_read_tasks(2)) == len(fleet)
    got = _sorted(_arrow(ray_cluster, ds), "log_time_ns", "source")
    want = _sorted(export_concat(bins, fleet, "/joint_states", tmp_path), "log_time_ns", "source")
    assert got.column_names == want.column_names
    assert got.schema == want.schema
    assert got.num_rows == want.num_rows > 0
    assert got.equals(want)
    assert sorted(set(got.column("source").to_pylist())) == sorted(map(str, fleet))


def test_split_file_gives_the_rows_of_one_task(ray_cluster: Any, bins: Dict[str, Path], recording: Path,
                                               tmp_path: Path) -> None:
    import pumalab
    import pumalab.ray

    small = max(1, recording.stat().st_size // 8)
    tasks = pumalab.ray.BagDatasource(recording, "/joint_states", target_bytes=small).get_read_tasks(2)
    chunks = pumalab.info(recording)["chunks"]
    assert 1 < len(tasks) <= chunks, (len(tasks), chunks)
    split = _arrow(ray_cluster, pumalab.ray.read_bags(recording, "/joint_states", target_bytes=small))
    whole = _arrow(ray_cluster, pumalab.ray.read_bags(recording, "/joint_states"))
    assert pumalab.ray.read_bags(recording, "/joint_states", target_bytes=small).count() == whole.num_rows
    count = next(t["count"] for t in pumalab.info(recording)["topics"] if t["topic"] == "/joint_states")
    assert split.num_rows == whole.num_rows == count
    # Each message in exactly one window: no duplicate, none lost.
    assert len(set(split.column("log_time_ns").to_pylist())) == count
    assert _sorted(split, "log_time_ns").equals(_sorted(whole, "log_time_ns"))
    want = export_concat(bins, [recording], "/joint_states", tmp_path)
    assert _sorted(split, "log_time_ns").equals(_sorted(want, "log_time_ns"))


def _cli_table(bins: Dict[str, Path], logs: List[Any], out: Path) -> Any:
    import pyarrow.parquet as pq

    from pumalab import _dataset

    r = cli(bins, "analyze", *logs, "--table", out, check=False)
    assert r.returncode in (0, 4), r.stderr
    t = pq.read_table(out)
    return t.cast(_dataset.no_views(t.schema))


def test_analyze_bags_equals_the_cli_table(ray_cluster: Any, bins: Dict[str, Path], fleet: List[Path],
                                           tmp_path: Path) -> None:
    import pumalab.ray

    # One read task (one CPU) per bag.
    assert len(pumalab.ray.FleetDatasource(fleet).get_read_tasks(2)) == len(fleet)
    got = _sorted(_arrow(ray_cluster, pumalab.ray.analyze_bags(fleet)), "source")
    # The directory, as a user runs it: its logs are the fleet, in path order.
    want = _sorted(_cli_table(bins, [fleet[0].parent], tmp_path / "t.parquet"), "source")
    assert got.schema == want.schema
    assert got.num_rows == len(fleet)
    # Exact: each row is the same library call on the same bag (one thread
    # either way), so every float is bit-identical.
    assert got.equals(want), _first_difference(got, want)


def _first_difference(a: Any, b: Any) -> str:
    for name in a.column_names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        if x != y:
            return f"{name}: {x} != {y}"
    return "no column differs"


def test_a_bag_lacking_columns_gives_nulls(ray_cluster: Any, bins: Dict[str, Path], fleet: List[Path],
                                           tmp_path: Path) -> None:
    import pyarrow as pa

    import pumalab.ray

    # A second schema: a run without its pose topics (no operational error).
    nopose = tmp_path / "nopose.mcap"
    r = cli(bins, "convert", fleet[0], "-o", nopose, "--topic", "/joint_states", "--topic", "/joint_reference",
            "--topic", "/joint_actual", check=False)
    assert r.returncode == 0, r.stderr
    logs = [fleet[1], nopose]

    got = _sorted(_arrow(ray_cluster, pumalab.ray.analyze_bags(logs)), "source")
    want = _sorted(_cli_table(bins, logs, tmp_path / "t.parquet"), "source")
    assert got.equals(want), _first_difference(got, want)
    row = {k: v[0] for k, v in got.filter(pa.compute.equal(got["source"], str(nopose))).to_pydict().items()}
    assert row["rms_x"] is None and row["max_abs_alpha"] is None
    assert row["rms_q1"] is not None

    # A topic the converted bag lacks: its rows come from the other bag only.
    poses = _arrow(ray_cluster, pumalab.ray.read_bags(logs, "/ee_pose"))
    assert set(poses.column("source").to_pylist()) == {str(fleet[1])}
    assert _sorted(poses, "log_time_ns").equals(_sorted(export_concat(bins, [fleet[1]], "/ee_pose", tmp_path),
                                                        "log_time_ns"))

    # A schema given with a fourth joint: its columns are null, the rest as read.
    from pumalab import _dataset

    base = _dataset.topic_schema(logs, "/joint_states")
    wide = base.append(pa.field("position.q4", pa.float64()))
    js = _arrow(ray_cluster, pumalab.ray.read_bags(logs, "/joint_states", schema=wide))
    assert js.column("position.q4").null_count == js.num_rows > 0
    plain = _arrow(ray_cluster, pumalab.ray.read_bags(logs, "/joint_states"))
    assert _sorted(js.drop_columns(["position.q4"]), "log_time_ns", "source").equals(
        _sorted(plain, "log_time_ns", "source").select([n for n in js.column_names if n != "position.q4"]))


def docstring_example(doc: str) -> str:
    """The code block after ``Example ...::`` in a module docstring (dedented)."""
    import textwrap

    lines = doc.split("\n")
    at = next(i for i, line in enumerate(lines) if line.startswith("Example") and line.endswith("::"))
    block = []
    for line in lines[at + 1:]:
        if line and not line.startswith("    "):
            break
        block.append(line)
    return textwrap.dedent("\n".join(block)).strip() + "\n"


def test_the_docstring_example_runs(ray_cluster: Any, bins: Dict[str, Path], fleet: List[Path],
                                    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    """The module docstring's example (quoted in the README) runs as written
    on the fleet in ``runs/``, the cluster already started (``ray.init()``
    joins it), and its results are the CLI's."""
    import pyarrow.compute as pc

    import pumalab.ray

    code = docstring_example(pumalab.ray.__doc__ or "")
    assert "ray.init()" in code
    (tmp_path / "runs").symlink_to(fleet[0].parent, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    ns: Dict[str, Any] = {}
    exec(compile(code.replace("ray.init()", "ray.init(ignore_reinit_error=True)"), "pumalab.ray example", "exec"), ns)
    want = _sorted(_cli_table(bins, ["runs"], tmp_path / "t.parquet"), "source")
    export = export_concat(bins, fleet, "/joint_states", tmp_path)
    assert ns["peak"] == pc.max(export["effort.q1"]).as_py()
    assert ns["fast"] == pc.sum(pc.greater(export["velocity.q3"], 0.7)).as_py() > 0
    import pyarrow as pa

    got = _sorted(pa.Table.from_pandas(ns["fleet"], preserve_index=False), "source")
    assert got.equals(want), _first_difference(got, want)
    assert "position.q1" in capsys.readouterr().out


def test_flags_reach_every_task(ray_cluster: Any, bins: Dict[str, Path], fleet: List[Path], tmp_path: Path) -> None:
    """analyze's flags go to every bag's task: two joints (no ``joint3``
    columns) and a velocity limit, as ``--joints q1,q2 --qd-max 0.5``."""
    import pumalab.ray

    logs = fleet[:2]
    got = _sorted(_arrow(ray_cluster, pumalab.ray.analyze_bags(logs, joints=["q1", "q2"], qd_max=0.5)), "source")
    r = cli(bins, "analyze", *logs, "--joints", "q1,q2", "--qd-max", "0.5", "--table", tmp_path / "t.parquet",
            check=False)
    assert r.returncode in (0, 4), r.stderr
    import pyarrow.parquet as pq

    from pumalab import _dataset

    want = pq.read_table(tmp_path / "t.parquet")
    want = _sorted(want.cast(_dataset.no_views(want.schema)), "source")
    assert "joint3" not in got.column_names and "joint2" in got.column_names
    assert got.equals(want), _first_difference(got, want)
    plain = _sorted(_arrow(ray_cluster, pumalab.ray.analyze_bags(logs)), "source")
    assert got.column("violations").to_pylist() != plain.column("violations").to_pylist()


def test_a_missing_log_is_named_before_any_task(ray_cluster: Any, fleet: List[Path], tmp_path: Path) -> None:
    import pumalab
    import pumalab.ray

    missing = tmp_path / "nope.mcap"
    with pytest.raises(pumalab.LogNotFoundError, match="nope.mcap"):
        pumalab.ray.read_bags([fleet[0], missing], "/joint_states")
    with pytest.raises(pumalab.LogNotFoundError, match="nope.mcap"):
        pumalab.ray.analyze_bags([fleet[0], missing])
    with pytest.raises(pumalab.Error, match="/no_such_topic"):
        pumalab.ray.read_bags(fleet, "/no_such_topic")
