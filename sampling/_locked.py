"""Objects that build state lazily under a lock of their own, and still pickle."""

from __future__ import annotations

import threading


class TakesTurns:
    """A mixin for objects whose lazy building takes turns under ``self._lock`` (an RLock: a build may nest).

    Lookups and texel traces of one texture or cube map may run on several threads (the report's
    traffic tasks): building a level or packing storage twice would keep it twice. A lock does not
    pickle (scenes go to worker processes), so each unpickled copy gets a lock of its own.
    """

    def _init_lock(self) -> None:
        self._lock = threading.RLock()

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        del state["_lock"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._init_lock()
