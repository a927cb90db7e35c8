"""Progress bars: tqdm on stderr when it is installed (optional extra ``progress``), else none.

One helper for every long command (the CLI's ``branch`` and ``paper``, ``branch(progress=True)``):

* :func:`progress_bar` -- a tqdm bar, or a do-nothing stand-in with the same methods
  (``update``, ``set_postfix_str``, ``set_description_str``, ``close``) when tqdm is
  missing or the bar is disabled;
* :func:`continuation_progress` -- the ``progress`` argument of a branch trace
  (``None``/``False``, ``True`` or a ``callable(step, eta, sigma)``) as the callback that
  :func:`galerkin_rod.continuation.trace_branch` takes.  A branch's length is unknown in
  advance (it ends at an event, eta_max or max_steps, whichever comes first), so its bar
  counts steps with no total instead of pretending to a fraction.
"""
from __future__ import annotations

import sys
from contextlib import contextmanager

__all__ = ["progress_bar", "continuation_progress", "have_tqdm"]


def have_tqdm():
    """Whether tqdm can be imported."""
    try:
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


class _NoBar:
    """Stands in for a tqdm bar that is off: every method does nothing."""

    n = 0

    def update(self, n=1):
        self.n += n

    def set_postfix_str(self, s="", refresh=True):
        pass

    def set_description_str(self, desc=None, refresh=True):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def progress_bar(total=None, desc=None, enable=None, unit="it", stream=None):
    """A tqdm progress bar on ``stream`` (default stderr), or a silent stand-in.

    Parameters
    ----------
    total : int or None
        Number of units; ``None``: indeterminate (a counter and a rate, no bar).
    desc : str, optional
        Label in front of the bar.
    enable : bool or None
        ``None`` (default): on only when ``stream`` is a terminal, so that logs
        and pipes stay clean; ``True``/``False`` force it.
    unit : str
    stream : file, optional

    Returns
    -------
    tqdm.tqdm or a stand-in with ``update``, ``set_postfix_str``,
    ``set_description_str`` and ``close`` (when disabled or without tqdm).
    """
    stream = sys.stderr if stream is None else stream
    if enable is None:
        isatty = getattr(stream, "isatty", None)
        enable = bool(isatty and isatty())
    if not enable:
        return _NoBar()
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    return tqdm(total=total, desc=desc, unit=unit, file=stream, leave=True, dynamic_ncols=True)


@contextmanager
def continuation_progress(progress, desc="branch", enable=True, stream=None):
    """The ``progress`` argument of a branch trace as a ``callable(step, eta, sigma)`` or None.

    ``None``/``False``: no callback; a callable is passed through; ``True``: a tqdm
    step counter (indeterminate: a branch's length is not known in advance) showing
    eta and sigma, closed on exit.  ``True`` without tqdm warns once and shows nothing.

    Raises
    ------
    TypeError
        For anything else (e.g. the string ``"yes"``).
    """
    if progress is None or progress is False:
        yield None
        return
    if callable(progress) and not isinstance(progress, bool):
        yield progress
        return
    if progress is not True:
        raise TypeError(f"progress = {progress!r} must be None, True/False or a "
                        "callable(step, eta, sigma)")
    if enable and not have_tqdm():
        import warnings
        warnings.warn("progress=True shows a bar only with tqdm installed "
                      "(pip install 'galerkin_rod[progress]')", UserWarning, stacklevel=4)
    bar = progress_bar(None, desc, enable=enable, unit="step", stream=stream)

    def report(step, eta, sigma):
        bar.update(max(0, step - bar.n))
        bar.set_postfix_str(f"eta = {eta:+.6f}, sigma = {sigma:.8f}", refresh=False)

    try:
        yield report
    finally:
        bar.close()
