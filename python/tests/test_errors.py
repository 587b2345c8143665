"""Errors and damage, as a Python user meets them (owned by the core API's
tests): a missing file, a file that is no log, an unknown topic, bad times,
unknown and refused flags raise the documented ``pumalab.Error`` subclasses
(which are also ``FileNotFoundError``/``ValueError``/``TypeError`` where
Python has one) naming the argument; and every damaged input ported from
``analysis/tests/broken_inputs.rs`` (``fixtures_damaged.py``) through
``info``, ``read``, ``messages``, ``batches`` and ``analyze`` raises a
``pumalab.Error`` or returns with a ``PartialLogWarning`` that names what
was lost (the result's ``.warnings``), ``strict=True`` raising
``PartialLogError`` instead, and never takes the interpreter down (each
batch of inputs runs in a child interpreter whose exit status is checked).
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Dict, List, Tuple

import pytest

import pumalab
from conftest import cli

HERE = Path(__file__).resolve().parent


# ---------------------------------------------------------------------------
# Bad arguments


def test_missing_file(tmp_path: Path) -> None:
    p = tmp_path / "nope.mcap"
    for call in (pumalab.info, pumalab.read, pumalab.analyze, lambda x: list(pumalab.messages(x)),
                 lambda x: pumalab.batches(x, "/joint_states")):
        with pytest.raises(pumalab.LogNotFoundError) as e:
            call(p)
        assert isinstance(e.value, FileNotFoundError)
        assert isinstance(e.value, pumalab.LogError) and isinstance(e.value, pumalab.Error)
        assert str(p) in str(e.value)
    with pytest.raises(FileNotFoundError):
        pumalab.table([p])


def test_not_a_log(tmp_path: Path) -> None:
    p = tmp_path / "notes.txt"
    p.write_text("hello, I am not a log\n" * 10)
    for call in (pumalab.info, pumalab.read, pumalab.analyze):
        with pytest.raises(pumalab.LogError) as e:
            call(p)
        assert not isinstance(e.value, FileNotFoundError)
        assert str(p) in str(e.value)


def test_a_path_must_be_a_path(recording: Path) -> None:
    with pytest.raises(TypeError, match="path"):
        pumalab.read(12)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="topics"):
        pumalab.read(recording, topics=5)  # type: ignore[arg-type]


def test_unknown_topic(recording: Path) -> None:
    for call, arg in ((lambda: pumalab.read(recording, topics=["/joint_states", "/nope"]), "topics"),
                      (lambda: pumalab.batches(recording, "/nope"), "topic"),
                      (lambda: pumalab.messages(recording, "/nope"), "topics")):
        with pytest.raises(pumalab.TopicNotFoundError) as e:
            call()
        assert isinstance(e.value, ValueError)
        msg = str(e.value)
        assert msg.startswith(f"{arg}:"), msg
        assert "/nope" in msg
        # The log's topics are listed.
        assert "/joint_states" in msg and "/tf_static" in msg, msg


@pytest.mark.parametrize("name", ["start", "end"])
@pytest.mark.parametrize("value", [-1, -0.5, float("nan"), float("inf"), "yesterday", "2024-13-45T00:00:00Z"])
def test_bad_times(recording: Path, name: str, value: Any) -> None:
    for call in (lambda **k: pumalab.read(recording, **k), lambda **k: pumalab.messages(recording, **k),
                 lambda **k: pumalab.batches(recording, "/tf", **k)):
        with pytest.raises(pumalab.ArgumentError) as e:
            call(**{name: value})
        assert isinstance(e.value, ValueError)
        assert str(e.value).startswith(f"{name}:"), str(e.value)


def test_naive_datetime_and_wrong_types(recording: Path) -> None:
    from datetime import datetime

    with pytest.raises(pumalab.ArgumentError, match="^start: .*timezone"):
        pumalab.read(recording, start=datetime(2026, 1, 1))
    with pytest.raises(TypeError, match="start"):
        pumalab.read(recording, start=True)
    with pytest.raises(TypeError, match="end"):
        pumalab.read(recording, end=[1])
    with pytest.raises(pumalab.ArgumentError, match="batch_rows"):
        pumalab.batches(recording, "/tf", batch_rows=0)
    with pytest.raises(TypeError, match="batch_rows"):
        pumalab.batches(recording, "/tf", batch_rows=1.5)  # type: ignore[arg-type]


@pytest.mark.parametrize("call", ["analyze", "table", "figures"])
def test_unknown_flag_is_a_type_error(recording: Path, tmp_path: Path, call: str) -> None:
    f = {"analyze": lambda **k: pumalab.analyze(recording, **k),
         "table": lambda **k: pumalab.table([recording], **k),
         "figures": lambda **k: pumalab.figures(recording, tmp_path, **k)}[call]
    with pytest.raises(TypeError) as e:
        f(max_lagg=0.5)
    assert not isinstance(e.value, pumalab.Error)
    assert "max_lagg" in str(e.value)
    assert "max_lag" in str(e.value).replace("max_lagg", "")  # the flags it takes are listed


@pytest.mark.parametrize("flag,value", [
    ("max_lag", -1),
    ("q_min", [float("nan")]),
    ("q_max", [1.0, float("nan"), 1.0]),
    ("qd_max", "fast"),
    ("sigma_min", -0.1),
])
def test_bad_flag_value_is_an_argument_error(recording: Path, flag: str, value: Any) -> None:
    with pytest.raises(pumalab.ArgumentError) as e:
        pumalab.analyze(recording, **{flag: value})
    assert isinstance(e.value, ValueError)
    assert str(e.value).startswith(f"{flag}:"), str(e.value)


def test_a_limit_list_of_the_wrong_length(recording: Path) -> None:
    """Known only once the log is open (3 joints): refused naming the flag,
    as the CLI's exit 1 (an AnalysisError, not an ArgumentError: see the
    report)."""
    with pytest.raises(pumalab.Error, match="tau-max: give one value or 3"):
        pumalab.analyze(recording, tau_max=[1, 2, 3, 4, 5, 6, 7])


def test_analysis_that_cannot_be_done(recording: Path) -> None:
    with pytest.raises(pumalab.AnalysisError) as e:
        pumalab.analyze(recording, actual="/tf")
    assert "/tf" in str(e.value) and str(recording) in str(e.value)
    # Joints the log does not have: analyzed as the CLI does, with warnings.
    r = pumalab.analyze(recording, joints=["no_such_joint"])
    assert any("no_such_joint" in w for w in r["warnings"])


def test_hierarchy() -> None:
    E = pumalab
    assert issubclass(E.LogNotFoundError, (E.LogError, FileNotFoundError))
    assert issubclass(E.PartialLogError, E.LogError)
    assert issubclass(E.TopicNotFoundError, ValueError) and issubclass(E.ArgumentError, ValueError)
    assert issubclass(E.OutputError, OSError)
    for c in (E.LogError, E.TopicNotFoundError, E.ArgumentError, E.AnalysisError, E.OutputError, E.Cancelled):
        assert issubclass(c, E.Error)
    assert issubclass(E.PartialLogWarning, UserWarning)


# ---------------------------------------------------------------------------
# Damaged inputs


@pytest.fixture(scope="module")
def damaged(bins: Dict[str, Path], formats: Dict[str, Path],
            tmp_path_factory: pytest.TempPathFactory) -> Dict[str, List[Tuple[str, Path]]]:
    """Every damaged input, by case (see fixtures_damaged.py)."""
    from conftest import record
    from fixtures_damaged import db3_cases, mcap_cases, ros1_cases

    d = tmp_path_factory.mktemp("damaged")
    real = record(bins, d / "real.mcap", "proj1", "duration=0.3")
    cases = mcap_cases(real, d)
    (d / "ros1").mkdir()
    cases["ros1"] = ros1_cases(formats["ros1"], d / "ros1")
    (d / "db3").mkdir()
    cases["db3"] = db3_cases(formats["db3"], d / "db3")
    return cases


def _run_batch(paths: List[Path], tmp: Path, k: int) -> Tuple[subprocess.CompletedProcess, List[Dict[str, Any]]]:
    listing = tmp / f"inputs-{k}.json"
    listing.write_text(json.dumps([str(p) for p in paths]))
    r = subprocess.run([sys.executable, str(HERE / "fixtures_damaged.py"), str(listing)],
                       capture_output=True, text=True, timeout=300)
    try:
        out = json.loads(r.stdout) if r.returncode == 0 else []
    except json.JSONDecodeError:
        out = []
    return r, out


@pytest.fixture(scope="module")
def outcomes(damaged: Dict[str, List[Tuple[str, Path]]], bins: Dict[str, Path],
             tmp_path_factory: pytest.TempPathFactory) -> Dict[str, Any]:
    """Each input through every call, in child interpreters (four batches,
    two at a time), with the CLI's ``analyze --json`` status of each."""
    tmp = tmp_path_factory.mktemp("runs")
    paths = [p for inputs in damaged.values() for _, p in inputs]
    batches = [paths[i::4] for i in range(4)]
    with ThreadPoolExecutor(2) as ex:
        runs = list(ex.map(lambda kb: _run_batch(kb[1], tmp, kb[0]), enumerate(batches)))
        statuses = dict(zip(paths, ex.map(
            lambda p: cli(bins, "analyze", "--json", p, check=False).returncode, paths)))
    return {"runs": runs, "analyze_status": {str(p): s for p, s in statuses.items()}, "paths": paths}


def test_no_damaged_input_crashes_the_interpreter(outcomes: Dict[str, Any]) -> None:
    for r, out in outcomes["runs"]:
        assert r.returncode == 0, f"child interpreter: status {r.returncode}\n{r.stderr[-3000:]}"
        assert "panicked" not in r.stderr, r.stderr[-3000:]
        assert out, "no outcome"
    n = sum(len(out) for _, out in outcomes["runs"])
    assert n == 6 * len(outcomes["paths"])


def _all(outcomes: Dict[str, Any]) -> List[Dict[str, Any]]:
    return [o for _, out in outcomes["runs"] for o in out]


def test_every_failure_is_a_pumalab_error_naming_the_input(outcomes: Dict[str, Any]) -> None:
    bad = []
    for o in _all(outcomes):
        if o["ok"]:
            continue
        if not o["is_pumalab"]:
            bad.append(f"{o['call']}({o['path']}): {o['error']} is not a pumalab.Error: {o['msg']}")
        elif o["error"] not in ("TopicNotFoundError",) and Path(o["path"]).name not in o["msg"]:
            bad.append(f"{o['call']}({o['path']}): the message does not name the file: {o['msg']}")
    assert not bad, "\n".join(bad)


def test_a_partial_result_warns_naming_what_was_lost(outcomes: Dict[str, Any]) -> None:
    bad = []
    for o in _all(outcomes):
        if not o["ok"] or o["call"] in ("info", "read_strict"):
            continue
        ws = [w for w in o["warnings"] if w["category"] == "PartialLogWarning"]
        where = f"{o['call']}({o['path']})"
        if o["partial"]:
            if len(ws) != 1:
                bad.append(f"{where}: partial, {len(ws)} PartialLogWarning(s)")
                continue
            if not o["result_warnings"]:
                bad.append(f"{where}: partial, but .warnings is empty")
            for text in o["result_warnings"]:
                if text not in ws[0]["message"]:
                    bad.append(f"{where}: the warning does not say `{text}`")
        elif ws:
            bad.append(f"{where}: a PartialLogWarning, but partial is {o['partial']}")
    assert not bad, "\n".join(bad)


def test_info_reports_damage_in_its_dict(outcomes: Dict[str, Any]) -> None:
    for o in _all(outcomes):
        if o["call"] == "info" and o["ok"]:
            assert not o["warnings"], o
            assert o["partial"] in (True, False)


def test_strict_raises_where_the_default_warns(outcomes: Dict[str, Any]) -> None:
    by = {(o["path"], o["call"]): o for o in _all(outcomes)}
    warned = 0
    for path in map(str, outcomes["paths"]):
        lax, strict = by[(path, "read")], by[(path, "read_strict")]
        if not lax["ok"]:
            assert not strict["ok"] and strict["error"] == lax["error"], (path, strict)
        elif lax["partial"]:
            warned += 1
            assert not strict["ok"] and strict["error"] == "PartialLogError", (path, strict)
            assert "PartialLogError" in strict["mro"] and "LogError" in strict["mro"]
            for text in lax["result_warnings"]:
                assert text in strict["msg"]
        else:
            assert strict["ok"] and not strict["warnings"], (path, strict)
    assert warned >= 10


def test_analyze_agrees_with_the_cli(outcomes: Dict[str, Any]) -> None:
    """``analyze`` raises where ``analyze --json`` exits 1, warns where it
    exits 4, and is quiet where it exits 0."""
    by = {o["path"]: o for o in _all(outcomes) if o["call"] == "analyze"}
    bad = []
    for path, status in outcomes["analyze_status"].items():
        o = by[path]
        warned = any(w["category"] == "PartialLogWarning" for w in o["warnings"])
        if status == 1 and o["ok"]:
            bad.append(f"{path}: the CLI fails (1), analyze() returns")
        elif status == 4 and not (o["ok"] and o["partial"] and warned):
            bad.append(f"{path}: the CLI says partial (4), analyze(): {o}")
        elif status == 0 and not (o["ok"] and not warned):
            bad.append(f"{path}: the CLI succeeds (0), analyze(): {o}")
        elif status not in (0, 1, 4):
            bad.append(f"{path}: the CLI exits {status}")
    assert not bad, "\n".join(bad)


def test_damage_keeps_what_can_be_read(damaged: Dict[str, List[Tuple[str, Path]]]) -> None:
    """A corrupt chunk costs its messages only: the rest of the topic is there."""
    (name, p), = damaged["flipped byte in a zstd chunk"]
    with pytest.warns(pumalab.PartialLogWarning, match="chunk at offset") as w:
        t = pumalab.read(p, "/joint_states")
    assert t.partial is True
    n = t["/joint_states"].num_rows
    assert 0 < n < 301
    assert str(w[0].message).count(str(p)) >= 1
    with pytest.raises(pumalab.PartialLogError, match="chunk at offset"):
        pumalab.read(p, "/joint_states", strict=True)
    b = pumalab.batches(p, "/joint_states", batch_rows=50)
    with pytest.warns(pumalab.PartialLogWarning):
        assert sum(x.num_rows for x in b) == n
    assert b.partial is True and b.warnings == t.warnings


def test_a_topic_lost_to_a_bad_schema_is_a_partial_read(damaged: Dict[str, List[Tuple[str, Path]]]) -> None:
    (_, p), = damaged["flipped byte in a schema"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = pumalab.read(p)
    assert "/joint_actual" not in t and any("/joint_actual" in w for w in t.warnings)
    assert t.partial is True
