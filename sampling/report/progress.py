"""Progress of a long run counted in seconds of work, so that its estimate of what is left is honest.

A comparison's steps differ by orders of magnitude (an uncached ground truth takes tens of
seconds, a filter's render a tenth of one), so counting steps would make any bar's estimate
useless. Each stage is planned with an estimate in seconds; while it runs it reports the fraction
of its own work done; when it ends its estimate is replaced by the time it took, and the caller
may re-estimate the stages still to come from what it has measured (the first renders, the first
timing round).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class _Stage:
    name: str
    estimate_s: float
    actual_s: float | None = None


class WorkProgress:
    """Stages of work with estimated durations; a listener sees every change.

    Args:
        listener: called with this object after every change (e.g. to redraw a bar).
        clock: seconds, monotonic (injected by tests).
    """

    def __init__(self, listener: Callable[[WorkProgress], None] | None = None, clock=time.perf_counter):
        self._stages: dict[str, _Stage] = {}
        self._listener = listener
        self._clock = clock
        self._current: _Stage | None = None
        self._started = 0.0
        self._fraction = 0.0

    def plan(self, name: str, estimate_s: float) -> None:
        """Add a stage (or re-estimate one not yet finished) expected to take ``estimate_s`` seconds."""
        stage = self._stages.get(name)
        if stage is not None and stage.actual_s is not None:
            raise ValueError(f"plan: stage {name!r} has already finished")
        self._stages.setdefault(name, _Stage(name, 0.0)).estimate_s = max(0.0, float(estimate_s))
        self._notify()

    def start(self, name: str) -> None:
        """Begin the planned stage ``name`` (finishing the current one, if any)."""
        if self._current is not None:
            self.finish()
        if name not in self._stages:
            raise KeyError(f"start: stage {name!r} was not planned")
        self._current = self._stages[name]
        self._started = self._clock()
        self._fraction = 0.0
        self._notify()

    def fraction(self, done: float) -> None:
        """The share in [0, 1] of the current stage's own work done so far."""
        self._fraction = min(1.0, max(0.0, float(done)))
        self._notify()

    def finish(self) -> float:
        """End the current stage; its estimate becomes the seconds it took, which are returned."""
        stage = self._current
        if stage is None:
            return 0.0
        stage.actual_s = self._clock() - self._started
        self._current = None
        self._notify()
        return stage.actual_s

    @property
    def label(self) -> str:
        """The current stage's name ("" between stages)."""
        return self._current.name if self._current is not None else ""

    @property
    def done_s(self) -> float:
        """Seconds of work done: finished stages as measured, the current one by its fraction."""
        done = sum(s.actual_s for s in self._stages.values() if s.actual_s is not None)
        if self._current is not None:
            done += self._fraction * self._current.estimate_s
        return done

    @property
    def total_s(self) -> float:
        """Finished stages as measured plus every other stage as estimated."""
        return sum(s.actual_s if s.actual_s is not None else s.estimate_s for s in self._stages.values())

    @property
    def remaining_s(self) -> float:
        """Estimated seconds still to come."""
        return max(0.0, self.total_s - self.done_s)

    def finished(self, name: str) -> float | None:
        """Seconds the stage ``name`` took, None while it has not finished."""
        stage = self._stages.get(name)
        return None if stage is None else stage.actual_s

    def durations(self) -> dict[str, float]:
        """Seconds each finished stage took, in planning order."""
        return {s.name: s.actual_s for s in self._stages.values() if s.actual_s is not None}

    def _notify(self) -> None:
        if self._listener is not None:
            self._listener(self)
