"""pumalab.dask on a real local Dask cluster (``distributed.LocalCluster``,
2 worker processes of one thread, started once for the module): its
DataFrames equal the CLI's outputs on the same bags (``export``'s Parquet,
``analyze --table``'s Parquet), and their ``meta`` agrees with the data."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List

import pytest

from conftest import cli, export_concat, need


@pytest.fixture(scope="module")
def client() -> Any:
    need("dask.dataframe")
    distributed = need("distributed")
    # Worker processes are spawned from this one's environment, so they
    # import the same pumalab (PYTHONPATH included).
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            yield c


def _computed(df: Any) -> Any:
    """A Dask DataFrame computed on the cluster, checked against its meta."""
    import pandas as pd

    out = df.compute()
    assert list(out.columns) == list(df._meta.columns)
    assert dict(out.dtypes) == dict(df._meta.dtypes), "the partitions' dtypes differ from meta"
    assert all(isinstance(t, pd.ArrowDtype) for t in out.dtypes)
    return out.reset_index(drop=True)


def _arrow_of(df: Any) -> Any:
    import pyarrow as pa

    return pa.Table.from_pandas(df, preserve_index=False)


def _cli_table(bins: Dict[str, Path], logs: List[Any], out: Path) -> Any:
    import pyarrow.parquet as pq

    from pumalab import _dataset

    r = cli(bins, "analyze", *logs, "--table", out, check=False)
    assert r.returncode in (0, 4), r.stderr
    t = pq.read_table(out)
    return t.cast(_dataset.no_views(t.schema))


def _sorted(t: Any, *keys: str) -> Any:
    return t.sort_by([(k, "ascending") for k in keys])


def _first_difference(a: Any, b: Any) -> str:
    for name in a.column_names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        if x != y:
            return f"{name}: {x} != {y}"
    return "no column differs"


def test_read_bags_equals_export_of_each_bag(client: Any, bins: Dict[str, Path], fleet: List[Path],
                                             tmp_path: Path) -> None:
    import pumalab.dask

    df = pumalab.dask.read_bags(fleet, "/joint_states")
    assert df.npartitions == len(fleet)
    got = _sorted(_arrow_of(_computed(df)), "log_time_ns", "source")
    want = _sorted(export_concat(bins, fleet, "/joint_states", tmp_path), "log_time_ns", "source")
    assert got.column_names == want.column_names
    assert got.schema == want.schema, f"{got.schema}\n!=\n{want.schema}"
    assert got.num_rows == want.num_rows > 0
    assert got.equals(want), _first_difference(got, want)
    # The work ran on the cluster's two worker processes.
    assert len(client.scheduler_info()["workers"]) == 2


def test_analyze_bags_equals_the_cli_table(client: Any, bins: Dict[str, Path], fleet: List[Path],
                                           tmp_path: Path) -> None:
    import pumalab.dask

    df = pumalab.dask.analyze_bags(fleet)
    assert df.npartitions == len(fleet)
    got = _sorted(_arrow_of(_computed(df)), "source")
    want = _sorted(_cli_table(bins, [fleet[0].parent], tmp_path / "t.parquet"), "source")
    assert got.schema == want.schema, f"{got.schema}\n!=\n{want.schema}"
    assert got.num_rows == len(fleet)
    # Exact: each row is the same library call on the same bag (one thread
    # either way), and Arrow-backed pandas keeps every float64 bit for bit.
    assert got.equals(want), _first_difference(got, want)


def test_a_bag_lacking_columns_gives_nulls(client: Any, bins: Dict[str, Path], fleet: List[Path],
                                           tmp_path: Path) -> None:
    import pyarrow as pa

    import pumalab.dask
    from pumalab import _dataset

    nopose = tmp_path / "nopose.mcap"
    r = cli(bins, "convert", fleet[0], "-o", nopose, "--topic", "/joint_states", "--topic", "/joint_reference",
            "--topic", "/joint_actual", check=False)
    assert r.returncode == 0, r.stderr
    logs = [fleet[1], nopose]

    rows = _computed(pumalab.dask.analyze_bags(logs))
    got = _sorted(_arrow_of(rows), "source")
    assert got.equals(_sorted(_cli_table(bins, logs, tmp_path / "t.parquet"), "source"))
    mine = rows[rows["source"] == str(nopose)].iloc[0]
    assert pd_isna(mine["rms_x"]) and pd_isna(mine["max_abs_alpha"]) and not pd_isna(mine["rms_q1"])

    poses = _computed(pumalab.dask.read_bags(logs, "/ee_pose"))
    assert set(poses["source"]) == {str(fleet[1])}
    assert _sorted(_arrow_of(poses), "log_time_ns").equals(
        _sorted(export_concat(bins, [fleet[1]], "/ee_pose", tmp_path), "log_time_ns"))

    # A schema with a fourth joint: null, and an unsigned column keeps its
    # type (ArrowDtype: no float64 from NumPy's missing values).
    base = _dataset.topic_schema(logs, "/joint_states")
    wide = base.append(pa.field("position.q4", pa.float64())).append(pa.field("seq.q4", pa.uint64()))
    js = _computed(pumalab.dask.read_bags(logs, "/joint_states", schema=wide))
    assert js["position.q4"].isna().all() and js["seq.q4"].isna().all() and len(js) > 0
    assert str(js["seq.q4"].dtype) == "uint64[pyarrow]"
    plain = _computed(pumalab.dask.read_bags(logs, "/joint_states"))
    keep = [c for c in js.columns if c not in ("position.q4", "seq.q4")]
    assert _sorted(_arrow_of(js[keep]), "log_time_ns", "source").equals(
        _sorted(_arrow_of(plain), "log_time_ns", "source"))


def pd_isna(v: Any) -> bool:
    import pandas as pd

    return bool(pd.isna(v))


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


def test_the_docstring_example_runs(client: Any, bins: Dict[str, Path], fleet: List[Path], tmp_path: Path,
                                    monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    """The module docstring's example (quoted in the README) runs as written
    on the fleet in ``runs/``, its ``Client()`` pointed at the module's
    cluster, and its results are the CLI's."""
    import pyarrow.compute as pc

    import pumalab.dask

    code = docstring_example(pumalab.dask.__doc__ or "")
    assert "Client()" in code
    (tmp_path / "runs").symlink_to(fleet[0].parent, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    ns: Dict[str, Any] = {}
    exec(compile(code.replace("Client()", f"Client({client.scheduler.address!r})"), "pumalab.dask example", "exec"), ns)
    assert len(ns["peak"]) == len(fleet)
    for log in fleet:
        export = export_concat(bins, [log], "/joint_states", tmp_path / log.stem)
        assert ns["peak"][f"runs/{log.name}"] == pc.max(export["effort.q1"]).as_py()
    want = _sorted(_cli_table(bins, ["runs"], tmp_path / "t.parquet"), "source")
    assert _sorted(_arrow_of(ns["fleet"].reset_index(drop=True)), "source").equals(want)
    assert "rms_q1" in capsys.readouterr().out
    ns["client"].close()


def test_flags_reach_every_task(client: Any, bins: Dict[str, Path], fleet: List[Path], tmp_path: Path) -> None:
    """analyze's flags go to every bag's task: two joints (no ``joint3``
    columns) and a velocity limit, as ``--joints q1,q2 --qd-max 0.5``."""
    import pumalab.dask

    logs = fleet[:2]
    df = pumalab.dask.analyze_bags(logs, joints=["q1", "q2"], qd_max=0.5)
    assert "joint3" not in df.columns and "joint2" in df.columns
    got = _sorted(_arrow_of(_computed(df)), "source")
    r = cli(bins, "analyze", *logs, "--joints", "q1,q2", "--qd-max", "0.5", "--table", tmp_path / "t.parquet",
            check=False)
    assert r.returncode in (0, 4), r.stderr
    import pyarrow.parquet as pq

    from pumalab import _dataset

    want = pq.read_table(tmp_path / "t.parquet")
    want = _sorted(want.cast(_dataset.no_views(want.schema)), "source")
    assert got.equals(want), _first_difference(got, want)
    plain = _sorted(_arrow_of(_computed(pumalab.dask.analyze_bags(logs))), "source")
    assert got.column("violations").to_pylist() != plain.column("violations").to_pylist()


def test_a_missing_log_is_named_before_any_task(client: Any, fleet: List[Path], tmp_path: Path) -> None:
    import pumalab
    import pumalab.dask

    missing = tmp_path / "nope.mcap"
    with pytest.raises(pumalab.LogNotFoundError, match="nope.mcap"):
        pumalab.dask.read_bags([fleet[0], missing], "/joint_states")
    with pytest.raises(pumalab.LogNotFoundError, match="nope.mcap"):
        pumalab.dask.analyze_bags([fleet[0], missing])
    with pytest.raises(pumalab.Error, match="/no_such_topic"):
        pumalab.dask.read_bags(fleet, "/no_such_topic")
