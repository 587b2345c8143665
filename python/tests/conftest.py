"""Fixtures of the Python package's tests (run by
``analysis/tests/python_package.rs``, which builds the wheel, installs it
into a temporary virtualenv and runs pytest there).

The recordings are made by the ``puma-record`` binary the Rust suite built,
and the tests compare with the ``puma-analyze`` binary's outputs: both are
found in ``PUMALAB_BIN_DIR`` (set by the Rust test; a run of pytest without
it skips every test that needs them, saying so).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pytest


def _bin_dir() -> Path:
    d = os.environ.get("PUMALAB_BIN_DIR")
    if not d:
        pytest.skip("PUMALAB_BIN_DIR is not set (the directory of puma-record and puma-analyze); "
                    "run the suite with `cargo test --workspace`")
    return Path(d)


@pytest.fixture(scope="session")
def bins() -> Dict[str, Path]:
    """The binaries: ``{"record": ..., "analyze": ...}``."""
    d = _bin_dir()
    out = {"record": d / "puma-record", "analyze": d / "puma-analyze"}
    for k, p in out.items():
        if not p.exists():
            pytest.fail(f"{p} does not exist (PUMALAB_BIN_DIR={d})")
    return out


def record(bins: Dict[str, Path], out: Path, scenario: str = "proj2_tuned", *sets: str) -> Path:
    """Records ``scenario`` (with ``--set`` overrides) into ``out``."""
    args = [str(bins["record"]), scenario, "-o", str(out)]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True)
    return out


@pytest.fixture(scope="session")
def recording(bins: Dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2-second proj2_tuned recording (14 k messages, every topic of a run)."""
    return record(bins, tmp_path_factory.mktemp("rec") / "p2.mcap", "proj2_tuned", "duration=2")


@pytest.fixture(scope="session")
def fleet(bins: Dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> List[Path]:
    """Four short runs of different scenarios and gains, in one directory."""
    d = tmp_path_factory.mktemp("fleet")
    return [
        record(bins, d / "a_tuned.mcap", "proj2_tuned", "duration=1"),
        record(bins, d / "b_low.mcap", "proj2_low", "duration=1"),
        record(bins, d / "c_high.mcap", "proj2_high", "duration=1.5"),
        record(bins, d / "d_kp.mcap", "proj2_tuned", "duration=1", "gains.kp=[800,600,200]"),
    ]


def cli(bins: Dict[str, Path], *args: Any, check: bool = True) -> subprocess.CompletedProcess:
    """Runs ``puma-analyze ARGS`` (quiet), output captured as text."""
    return subprocess.run([str(bins["analyze"]), "--quiet", *map(str, args)],
                          check=check, capture_output=True, text=True)


def cli_json(bins: Dict[str, Path], *args: Any) -> Any:
    """``puma-analyze ARGS`` 's JSON on stdout (status 0 or 4)."""
    r = cli(bins, *args, check=False)
    if r.returncode not in (0, 4):
        raise AssertionError(f"puma-analyze {' '.join(map(str, args))}: status {r.returncode}: {r.stderr}")
    return json.loads(r.stdout)


def cli_export(bins: Dict[str, Path], log: Path, out: Path, *topics: str) -> Dict[str, Path]:
    """``export`` of ``log`` (every topic, or ``topics``) into ``out``:
    topic -> its Parquet file, from the manifest."""
    args: List[Any] = ["export", log, "-o", out, "--force"]
    for t in topics:
        args += ["--topic", t]
    r = cli(bins, *args, check=False)
    assert r.returncode in (0, 4), r.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    return {t["topic"]: out / t["file"] for t in manifest["tables"]}


def required() -> bool:
    """Whether optional packages are required (CI, or ``PUMALAB_REQUIRE_PY=1``),
    as ``tests/support/python.rs`` decides."""
    ci = os.environ.get("CI", "")
    return os.environ.get("PUMALAB_REQUIRE_PY") == "1" or (ci not in ("", "0", "false"))


def need(module: str) -> Any:
    """Imports an optional module, or skips the test (fails when
    :func:`required`) naming it and the install command; for fixtures too."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        msg = f"{module} is not installed: python3 -m pip install -r .ci/requirements.txt"
        if required():
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture
def has(request: pytest.FixtureRequest):
    """``has("ray")``: :func:`need` as a fixture."""
    return need


def export_concat(bins: Dict[str, Path], logs: List[Path], topic: str, out: Path) -> Any:
    """``export``'s table of ``topic`` of every log that has it, each with a
    last ``source`` column (the log's path), concatenated, strings as
    ``string`` (what the engines' blocks hold)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from pumalab import _dataset

    tables = []
    for i, log in enumerate(logs):
        files = cli_export(bins, log, out / f"x{i}", topic)
        if topic not in files:
            continue
        t = pq.read_table(files[topic])
        t = t.append_column("source", pa.array([str(log)] * t.num_rows, pa.string()))
        tables.append(t.cast(_dataset.no_views(t.schema)))
    return pa.concat_tables(tables, promote_options="permissive")


def which_java() -> bool:
    """Whether a ``java`` runs here (Spark needs Java 17)."""
    return shutil.which("java") is not None


# ---------------------------------------------------------------------------
# The core API's fixtures (test_read.py, test_api.py, test_errors.py,
# test_host.py); the builders are in fixtures_formats.py.


@pytest.fixture(scope="session")
def formats(recording: Path, tmp_path_factory: pytest.TempPathFactory) -> Dict[str, Path]:
    """The ``recording`` in every format: ``{"mcap": ..., "ros1": ...,
    "db3": ...}`` (the ROS 1 bag and the ``.db3`` written by Python
    rosbags / sqlite3 from its messages)."""
    from fixtures_formats import db3_of, ros1_bag_of

    d = tmp_path_factory.mktemp("formats")
    return {
        "mcap": recording,
        "ros1": ros1_bag_of(recording, d / "p2.bag"),
        "db3": db3_of(recording, d / "p2.db3"),
    }


@pytest.fixture(scope="session")
def service_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``analysis/tests/py/service_events.py``'s MCAP of service events."""
    from fixtures_formats import service_events_bag

    return service_events_bag(tmp_path_factory.mktemp("srv") / "services.mcap")


@pytest.fixture(scope="session")
def long_recording(bins: Dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 25-second proj2_tuned recording (180 k messages): long enough that
    a read takes a few hundred milliseconds."""
    return record(bins, tmp_path_factory.mktemp("long") / "long.mcap", "proj2_tuned", "duration=25")
