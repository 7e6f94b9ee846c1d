"""The one bounded cache of the simulator: least recently used entries go first."""

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

Value = TypeVar("Value")


class LruCache(Generic[Value]):
    """At most ``capacity`` values, each built once by ``get`` and reused while it stays.

    Every cached value here is a pure function of its key (a spectrum of a wind, a
    wake of a ship, a simulator of its settings), so an evicted one is rebuilt
    equal to the bit. Safe across threads (a batch's parts, ``SarSimulator.batch_threads``):
    the entries are read and written under a lock, and a value is built outside it, so two
    threads that miss the same key may both build it, and both get the one kept first.

    Args:
        capacity: how many values to keep; 0 keeps none.
    """

    def __init__(self, capacity: int):
        self.capacity = capacity
        self._values: OrderedDict[Hashable, Value] = OrderedDict()
        self._lock = threading.Lock()

    def __getstate__(self) -> dict[str, object]:
        return {"capacity": self.capacity, "_values": self._values}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._values)

    def clear(self) -> None:
        """Drop every kept value."""
        with self._lock:
            self._values.clear()

    def get(self, key: Hashable, build: Callable[[], Value]) -> Value:
        """The value of ``key``, built by ``build()`` if it is not kept."""
        with self._lock:
            if key in self._values:
                self._values.move_to_end(key)
                return self._values[key]
        value = build()  # not under the lock: a build may read this cache itself
        if self.capacity > 0:
            with self._lock:
                value = self._values.setdefault(key, value)
                self._values.move_to_end(key)
                while len(self._values) > self.capacity:
                    self._values.popitem(last=False)
        return value
