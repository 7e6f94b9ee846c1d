"""The one bounded cache of the simulator: least recently used entries go first."""

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

Value = TypeVar("Value")


class LruCache(Generic[Value]):
    """At most ``capacity`` values, each built once by ``get`` and reused while it stays.

    Every cached value here is a pure function of its key (a spectrum of a wind, a
    wake of a ship, a simulator of its settings), so an evicted one is rebuilt
    equal to the bit.

    Args:
        capacity: how many values to keep; 0 keeps none.
    """

    def __init__(self, capacity: int):
        self.capacity = capacity
        self._values: OrderedDict[Hashable, Value] = OrderedDict()

    def __len__(self) -> int:
        return len(self._values)

    def clear(self) -> None:
        """Drop every kept value."""
        self._values.clear()

    def get(self, key: Hashable, build: Callable[[], Value]) -> Value:
        """The value of ``key``, built by ``build()`` if it is not kept."""
        if key in self._values:
            self._values.move_to_end(key)
            return self._values[key]
        value = build()
        if self.capacity > 0:
            self._values[key] = value
            while len(self._values) > self.capacity:
                self._values.popitem(last=False)
        return value
