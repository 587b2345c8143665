"""The package itself: what it is built as and what importing it costs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pumalab


def _cargo_version() -> str:
    # python/tests -> the workspace's Cargo.toml holds the version.
    for line in (Path(__file__).resolve().parents[2] / "Cargo.toml").read_text().splitlines():
        if line.startswith("version = "):
            return line.split('"')[1]
    raise AssertionError("no version in Cargo.toml")


def test_version_is_the_crates():
    assert pumalab.__version__ == _cargo_version()


def test_the_extension_is_abi3():
    name = Path(pumalab._native.__file__).name
    assert name.endswith(".abi3.so"), name


def test_import_needs_no_optional_package():
    # pyarrow, polars, pandas and the engines are optional: importing
    # pumalab (and reading) must not import them.
    code = (
        "import sys, pumalab\n"
        "heavy = [m for m in ('pyarrow', 'polars', 'pandas', 'ray', 'dask', 'pyspark') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_public_function_has_a_docstring():
    for name in pumalab.__all__:
        obj = getattr(pumalab, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
