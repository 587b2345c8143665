"""pumalab's exceptions and warning.

Every error pumalab raises is a :class:`Error`; each carries the message the
``puma-analyze`` command line prints for the same failure (the file, the
byte offset, the topic). Where Python has a class for the kind of failure,
the exception is also one of those, so that ``except FileNotFoundError`` and
``except ValueError`` work as a Python user expects:

- :class:`LogError`: the input is not a log, or is damaged beyond reading;
  :class:`LogNotFoundError` (also a ``FileNotFoundError``) when it is not
  there; :class:`PartialLogError` when ``strict=True`` and part of the log
  could not be read;
- :class:`TopicNotFoundError` (also a ``ValueError``): a topic asked for is
  not in the log;
- :class:`ArgumentError` (also a ``ValueError``): an argument's value is
  refused (a negative time, a NaN limit); an argument that does not exist
  is a plain ``TypeError``, as for any Python function;
- :class:`AnalysisError`: the log reads, but cannot be analyzed as asked
  (no joint-state topic, joints that are not in it);
- :class:`OutputError` (also an ``OSError``): an output cannot be written
  (it exists and ``force`` is not given, or the disk refuses);
- :class:`Cancelled`: the call was stopped by a Ctrl-C received while it
  ran in another thread (the main thread gets ``KeyboardInterrupt``).

:class:`PartialLogWarning` is the warning of a result read from a damaged
log: it names what was lost, as the result's ``.warnings`` do.
"""

__all__ = [
    "Error",
    "LogError",
    "LogNotFoundError",
    "PartialLogError",
    "TopicNotFoundError",
    "ArgumentError",
    "AnalysisError",
    "OutputError",
    "Cancelled",
    "PartialLogWarning",
]


class Error(Exception):
    """Base class of every pumalab error."""


class LogError(Error):
    """The input is not a log pumalab reads, or is too damaged to read."""


class LogNotFoundError(LogError, FileNotFoundError):
    """The log (or a file of a bag directory) does not exist."""


class PartialLogError(LogError):
    """``strict=True``, and part of the log could not be read or decoded."""


class TopicNotFoundError(Error, ValueError):
    """A topic asked for is not in the log (the message lists those that are)."""


class ArgumentError(Error, ValueError):
    """An argument's value is refused; the message names the argument."""


class AnalysisError(Error):
    """The log reads, but cannot be analyzed as asked."""


class OutputError(Error, OSError):
    """An output cannot be written (it exists, or writing fails)."""


class Cancelled(Error):
    """Stopped by a Ctrl-C received while the call ran in another thread."""


class PartialLogWarning(UserWarning):
    """Part of the log could not be read or decoded; the message says what."""
