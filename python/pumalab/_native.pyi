"""Type stubs of pumalab's extension module (``python/src/``): the library
calls behind :mod:`pumalab`'s functions. Use :mod:`pumalab`; these are its
building blocks, and their JSON results are parsed there."""

from typing import Any, Iterator, List, Optional, Sequence, Tuple

__version__: str
BATCH_ROWS: int

class NativeTable:
    """A table: polars batches handed over as an Arrow C stream."""

    @property
    def num_rows(self) -> int: ...
    @property
    def column_names(self) -> List[str]: ...
    @property
    def num_batches(self) -> int: ...
    def __arrow_c_stream__(self, requested_schema: Any = None) -> Any: ...

class Stream(Iterator[Any]):
    """An iterator off a worker thread: ``NativeTable`` batches
    (:func:`batches`) or chunks of ``cat``'s lines, JSON text (:func:`messages`)."""

    def __iter__(self) -> "Stream": ...
    def __next__(self) -> Any: ...
    @property
    def partial(self) -> Optional[bool]: ...
    @property
    def warnings(self) -> List[str]: ...

def info(path: str, msg_path: Optional[Sequence[str]] = None) -> str:
    """``info --json``, as JSON text."""
def read(
    path: str,
    topics: Optional[Sequence[str]] = None,
    start: Optional[str] = None,
    end: Optional[str] = None,
    msg_path: Optional[Sequence[str]] = None,
) -> Tuple[List[Tuple[str, Optional[str], NativeTable]], bool, List[str]]:
    """``([(topic, type, table)], partial, warnings)``: export's tables."""
def schema(path: str, topic: str, msg_path: Optional[Sequence[str]] = None) -> Optional[NativeTable]:
    """The columns of ``topic``'s table (no rows), from its first batch."""
def batches(
    path: str,
    topic: str,
    batch_rows: int,
    start: Optional[str] = None,
    end: Optional[str] = None,
    msg_path: Optional[Sequence[str]] = None,
) -> Stream:
    """One topic's table in batches of ``batch_rows``."""
def messages(
    path: str,
    topics: Optional[Sequence[str]] = None,
    start: Optional[str] = None,
    end: Optional[str] = None,
    msg_path: Optional[Sequence[str]] = None,
) -> Stream:
    """``cat``'s lines."""
def analyze(paths: Sequence[str], msg_path: Optional[Sequence[str]] = None, **flags: Any) -> str:
    """``analyze --json``, as JSON text."""
def table(
    paths: Sequence[str],
    jobs: Optional[int] = None,
    msg_path: Optional[Sequence[str]] = None,
    single_thread: bool = False,
    **flags: Any,
) -> Tuple[NativeTable, bool, List[str]]:
    """``analyze --table``'s rows: ``(table, partial, warnings)``."""
def table_schema(joints: int) -> NativeTable:
    """The columns of ``analyze --table`` for ``joints`` joints (no rows)."""
def joints(path: str, msg_path: Optional[Sequence[str]] = None, **flags: Any) -> List[str]:
    """The joints ``analyze`` analyzes in ``path``."""
def figures(
    paths: Sequence[str],
    output: str,
    jobs: Optional[int] = None,
    msg_path: Optional[Sequence[str]] = None,
    **flags: Any,
) -> str:
    """``figures --json``, as JSON text."""
def convert(
    src: str,
    dst: str,
    topics: Optional[Sequence[str]] = None,
    force: bool = False,
    msg_path: Optional[Sequence[str]] = None,
) -> str:
    """``convert --json``, as JSON text."""
def run_flags() -> List[Tuple[str, bool]]:
    """The analysis keywords and whether each is a switch."""
