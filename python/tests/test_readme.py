"""The README's "## Python" section runs: each of its ```python blocks is
executed in a fresh interpreter, in a directory holding the files the
examples name (``run.mcap``: a recording; ``runs/``: a directory of them),
so that the README cannot drift from the package."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import List

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
SECTION = "## Python"


def blocks() -> List[str]:
    text = README.read_text()
    start = text.index(f"\n{SECTION}\n")
    end = text.find("\n## ", start + 1)
    section = text[start : end if end >= 0 else len(text)]
    return re.findall(r"^```python\n(.*?)^```", section, re.S | re.M)


def test_the_section_has_examples():
    assert blocks(), f"README.md's {SECTION} has no python block"


@pytest.mark.parametrize("index", range(len(blocks())))
def test_readme_block_runs(index, recording, fleet, tmp_path, has):
    code = blocks()[index]
    for module in ("polars", "pyarrow", "ray", "dask", "pyspark"):
        if re.search(rf"^\s*(import|from) {module}\b", code, re.M):
            has(module)
    shutil.copy(recording, tmp_path / "run.mcap")
    (tmp_path / "runs").mkdir()
    for f in fleet:
        shutil.copy(f, tmp_path / "runs" / f.name)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, f"README block {index} failed:\n{code}\n--- stderr\n{r.stderr[-4000:]}"


def _section(heading: str) -> str:
    text = README.read_text()
    start = text.index(f"\n{heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else len(text)]


def _words(code: str) -> str:
    return " ".join(code.split())


def test_the_ray_and_dask_examples_are_the_modules_own():
    """README.md's Ray and Dask examples are their modules' docstring
    examples, which test_ray.py and test_dask.py run on a real cluster (the
    Spark example is run by test_spark.py)."""
    import pumalab.dask
    import pumalab.ray

    section = _section("## Python on clusters")
    found = re.findall(r"^```python\n(.*?)^```", section, re.S | re.M)
    ray_blocks = [b for b in found if "pumalab.ray" in b]
    dask_blocks = [b for b in found if "pumalab.dask" in b]
    assert len(ray_blocks) == 1 and len(dask_blocks) == 1, found
    assert _words(ray_blocks[0]) in _words(pumalab.ray.__doc__ or "")
    assert _words(dask_blocks[0]) in _words(pumalab.dask.__doc__ or "")
