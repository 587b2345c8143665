"""``pumalab.info``, ``analyze``, ``table``, ``convert`` and ``figures``
against the command line (owned by the core API's tests): each returns what
``puma-analyze info --json``, ``analyze --json``, ``analyze --table``,
``convert`` and ``figures`` give on the same input with the same flags;
and the package documents itself (docstrings, type stubs).
"""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path
from typing import Any, Dict, List

import pytest

import pumalab
from conftest import cli, cli_json

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")


def flags_argv(flags: Dict[str, Any]) -> List[str]:
    """Keyword flags as the command line's ``--flag=value``."""
    out = []
    for k, v in flags.items():
        if isinstance(v, (list, tuple)):
            v = ",".join(map(str, v))
        out.append(f"--{k.replace('_', '-')}={v}")
    return out


@pytest.mark.parametrize("kind", ["mcap", "ros1", "db3"])
def test_info_equals_cli(bins: Dict[str, Path], formats: Dict[str, Path], kind: str) -> None:
    got = pumalab.info(formats[kind])
    assert got == cli_json(bins, "info", "--json", formats[kind])
    assert got["messages"] == 14311
    assert got["partial"] is False


def test_info_takes_pathlike_and_str(recording: Path) -> None:
    assert pumalab.info(str(recording)) == pumalab.info(recording)


FLAG_SETS: List[Dict[str, Any]] = [
    {},
    {"max_lag": 0.5},
    {"q_min": [-3.0, -1.0, -1.5], "q_max": [0.7, 4.0, 1.7]},
    {"qd_max": 0.5, "tau_max": [100, 50, 10]},
    {"joints": ["q1", "q2", "q3"], "actual": "/joint_actual", "reference": "/joint_reference"},
    {"joints": ["q1", "q2"]},
    {"sigma_min": 0.05, "max_lag": 0.1},
]


@pytest.mark.parametrize("flags", FLAG_SETS, ids=lambda f: ",".join(f) or "defaults")
def test_analyze_equals_cli(bins: Dict[str, Path], recording: Path, flags: Dict[str, Any]) -> None:
    got = pumalab.analyze(recording, **flags)
    want = cli_json(bins, "analyze", "--json", *flags_argv(flags), recording)
    assert got == want
    assert got["partial"] is False
    assert got["tracking"]["joint"][0]["samples"] > 1000
    if "q_min" in flags:
        assert got["limits"]["q_min"] == flags["q_min"]
    if flags.get("joints") == ["q1", "q2"]:
        assert [j["name"] for j in got["tracking"]["joint"]] == ["q1", "q2"]


def test_analyze_flags_change_the_result(recording: Path) -> None:
    """The flags are not dropped on the way: tighter limits give violations."""
    loose = pumalab.analyze(recording)
    tight = pumalab.analyze(recording, qd_max=0.01)
    assert tight["limits"]["qd_max"] == [0.01, 0.01, 0.01]
    assert tight["limits"] != loose["limits"]
    assert tight["violations"] != loose["violations"]


@pytest.mark.parametrize("kind", ["ros1", "db3"])
def test_analyze_every_format(bins: Dict[str, Path], formats: Dict[str, Path], kind: str) -> None:
    flags = {"actual": "/joint_actual", "reference": "/joint_reference"}
    got = pumalab.analyze(formats[kind], **flags)
    assert got == cli_json(bins, "analyze", "--json", *flags_argv(flags), formats[kind])


def test_analyze_directory_gives_a_list(bins: Dict[str, Path], fleet: List[Path]) -> None:
    d = fleet[0].parent
    got = pumalab.analyze(d)
    assert isinstance(got, list) and len(got) == len(fleet)
    assert got == cli_json(bins, "analyze", "--json", d)


def _table_parquet(bins: Dict[str, Path], paths: List[Any], out: Path, *flags: str) -> Any:
    r = cli(bins, "analyze", *flags, "--table", out, *paths, check=False)
    assert r.returncode in (0, 4), r.stderr
    return pq.read_table(out)


def _same(got: Any, want: Any) -> None:
    from test_read import assert_same_table

    assert_same_table(got, want, "table")


def test_table_equals_cli(bins: Dict[str, Path], fleet: List[Path], tmp_path: Path) -> None:
    got = pumalab.table(fleet)
    assert isinstance(got, pumalab.Table)
    assert got.num_rows == len(fleet)
    want = _table_parquet(bins, fleet, tmp_path / "t.parquet")
    _same(got, want)
    # A directory of logs, jobs=1, is the same table.
    _same(pumalab.table(fleet[0].parent, jobs=1), want)


def test_table_with_flags_equals_cli(bins: Dict[str, Path], fleet: List[Path], tmp_path: Path) -> None:
    flags = {"max_lag": 0.25, "qd_max": [0.3, 0.3, 0.5]}
    got = pumalab.table(fleet[:2], jobs=2, **flags)
    want = _table_parquet(bins, fleet[:2], tmp_path / "t.parquet", *flags_argv(flags))
    _same(got, want)
    assert got.num_rows == 2


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize("kind", ["mcap", "ros1", "db3"])
def test_convert(bins: Dict[str, Path], formats: Dict[str, Path], tmp_path: Path, kind: str) -> None:
    src = formats[kind]
    before = (_digest(src), src.stat().st_mtime_ns)
    dst = tmp_path / "out.mcap"
    r = pumalab.convert(src, dst)
    assert isinstance(r, dict)
    assert dst.exists()
    info = cli_json(bins, "info", "--json", dst)
    assert info["messages"] == 14311
    assert info["partial"] is False
    counts = {(t["topic"], t["count"]) for t in info["topics"]}
    assert counts == {(t["topic"], t["count"]) for t in pumalab.info(src)["topics"]}
    # The converted file reads as the original does (same joint positions).
    a = pa.table(pumalab.read(dst, "/joint_states")["/joint_states"])
    b = pa.table(pumalab.read(src, "/joint_states")["/joint_states"])
    assert a.column("position.q2").equals(b.column("position.q2"))
    # It is not replaced without force.
    out_before = _digest(dst)
    with pytest.raises(pumalab.OutputError) as e:
        pumalab.convert(src, dst)
    assert isinstance(e.value, OSError) and isinstance(e.value, pumalab.Error)
    assert str(dst) in str(e.value)
    assert _digest(dst) == out_before
    pumalab.convert(src, dst, topics=["/tf"], force=True)
    assert [t["topic"] for t in cli_json(bins, "info", "--json", dst)["topics"]] == ["/tf"]
    # The input is never modified.
    assert (_digest(src), src.stat().st_mtime_ns) == before


def test_convert_onto_itself_is_refused(recording: Path) -> None:
    before = _digest(recording)
    with pytest.raises(pumalab.OutputError):
        pumalab.convert(recording, recording, force=True)
    assert _digest(recording) == before


def test_figures(bins: Dict[str, Path], recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "figs"
    r = pumalab.figures(recording, out, jobs=1)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs, "no PNG written"
    for p in out.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    captions = (out / "CAPTIONS.md").read_text()
    for name in pngs:
        assert name in captions
    assert r["partial"] is False
    files = [Path(f["file"]).name for f in r["figures"]]
    assert sorted(files) == pngs
    # The command line renders the same set of figures.
    cli_out = tmp_path / "cli"
    c = cli(bins, "figures", recording, "-o", cli_out, check=False)
    assert c.returncode == 0, c.stderr
    assert sorted(p.name for p in cli_out.glob("*.png")) == pngs


PUBLIC = ["info", "read", "batches", "messages", "analyze", "table", "convert", "figures"]


def test_every_public_function_is_documented() -> None:
    assert set(PUBLIC) <= set(pumalab.__all__)
    for name in pumalab.__all__:
        obj = getattr(pumalab, name)
        if callable(obj) and not isinstance(obj, int):
            doc = inspect.getdoc(obj)
            assert doc and len(doc) > 20, f"pumalab.{name} has no docstring"
    for name in PUBLIC:
        doc = inspect.getdoc(getattr(pumalab, name))
        sig = inspect.signature(getattr(pumalab, name))
        assert "path" in str(sig) or "src" in str(sig), name
        assert doc is not None
    for name in ("analyze", "table", "figures"):
        doc = inspect.getdoc(getattr(pumalab, name))
        assert "max_lag" in doc and "q_min" in doc, f"{name}'s docstring does not list the flags"
    for cls in (pumalab.Table, pumalab.Tables, pumalab.Batches, pumalab.Messages):
        assert inspect.getdoc(cls)
    for m in ("to_arrow", "to_polars", "to_pandas", "__arrow_c_stream__"):
        assert inspect.getdoc(getattr(pumalab.Table, m)), m


def test_type_stubs_if_present() -> None:
    pkg = Path(pumalab.__file__).parent
    stubs = list(pkg.glob("*.pyi"))
    if not stubs:
        pytest.skip("no .pyi stubs in the package (py.typed and inline hints only)")
    assert (pkg / "py.typed").exists()
    text = "\n".join(p.read_text() for p in stubs)
    for name in PUBLIC:
        assert f"def {name}(" in text, f"{name} is not in the stubs"
