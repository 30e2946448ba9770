"""Progress bars of the long commands on stderr, drawn by :mod:`tqdm`.

The computations report progress through a callable and know nothing of how it
is shown; two forms are used:

* ``progress(label, fraction)``, the Monte Carlo study
  (:func:`replication.montecarlo.montecarlo`): :class:`ProgressBar`, one bar per
  label, ``label [#####.....]  50.0%``;
* ``progress(done, total)``, a sweep (:func:`replication.sweeps.sweep`):
  :class:`CountBar`, ``label [#####.....] 3/9 points    4.2 s``.

A bar ends its line when it is complete. tqdm's monitor thread is not started
(a subclass with no monitor interval): the bars are redrawn by the calls only.
"""

from __future__ import annotations

import functools
import sys

__all__ = ["ProgressBar", "CountBar"]


@functools.cache
def _bar_class():
    """tqdm without its monitor thread (imported on first use: tqdm takes 60 ms to import)."""
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0

    return Bar


def _tqdm(stream, width: int, desc: str, total: float, initial: float, counts: str):
    """A tqdm bar on ``stream`` (default: ``sys.stderr`` now) with ``#`` and ``.`` cells; ``counts`` follows the bar."""
    return _bar_class()(
        total=total,
        initial=initial,
        desc=desc,
        file=sys.stderr if stream is None else stream,
        ascii=".#",
        bar_format=f"{{desc}} [{{bar:{width}}}] {counts}",
        dynamic_ncols=False,
    )


class _Closing:
    """A bar closed when its ``with`` block ends, however it ends (an interrupted
    command leaves no bar for the interpreter to finalise on a closed stream)."""

    _bar = None

    def close(self) -> None:
        """Draw the current bar once more and end its line (if a bar is drawn)."""
        if self._bar is not None:
            self._bar.close()
        self._bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ProgressBar(_Closing):
    """``progress(label, fraction)`` as one tqdm bar per label: ``label [#####.....]  50.0%``.

    Redrawn when the whole percentage changes (at most every tenth of a second,
    tqdm's default); a fraction of 1 completes the bar and ends its line, and so
    does a new label.

    Parameters
    ----------
    stream : file, optional
        Default: ``sys.stderr`` when a bar starts.
    width : int
        Cells of the bar.
    """

    def __init__(self, stream=None, width: int = 30):
        self.stream, self.width = stream, width
        self._bar = None
        self._label = None
        self._last = None

    def __call__(self, label: str, fraction: float) -> None:
        fraction = min(max(float(fraction), 0.0), 1.0)
        key = (label, int(fraction * 100))
        if key == self._last:
            return
        self._last = key
        if label != self._label:
            self.close()
            self._label = label
            self._bar = _tqdm(self.stream, self.width, f"{label:<34s}", 1.0, fraction, "{percentage:5.1f}%")
        elif fraction >= 1.0:
            self._bar.n = fraction  # drawn once, by close
        else:
            self._bar.update(fraction - self._bar.n)
        if fraction >= 1.0:
            self.close()

    def close(self) -> None:
        """Draw the current bar once more and end its line (if a bar is drawn)."""
        super().close()
        self._label = None


class CountBar(_Closing):
    """``progress(done, total)`` as one tqdm bar: ``label [#####.....] 3/9 points    4.2 s``.

    Parameters
    ----------
    label : str
    stream : file, optional
        Default: ``sys.stderr`` when the bar starts.
    width : int
        Cells of the bar.
    unit : str
        What is counted.
    """

    def __init__(self, label: str, stream=None, width: int = 30, unit: str = "points"):
        self.label, self.stream, self.width, self.unit = label, stream, width, unit
        self._bar = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            self._bar = _tqdm(self.stream, self.width, self.label, total, done, f"{{n_fmt}}/{{total_fmt}} {self.unit} {{elapsed_s:6.1f}} s")
        elif done >= total:
            self._bar.n = done  # drawn once, by close
        else:
            self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()
