import itertools

from wakeml.bench import timing


def test_quickest_interleaved_times_each_in_turn_and_keeps_each_ones_quickest(monkeypatch):
    clock = [0.0]
    monkeypatch.setattr(timing.time, "perf_counter", lambda: clock[0])
    calls: list[str] = []
    # Each call takes the next of its own durations on the fake clock.
    durations = {"a": itertools.cycle([3.0, 1.0, 2.0]), "b": itertools.cycle([5.0, 7.0, 4.0])}

    def call(name: str) -> None:
        calls.append(name)
        clock[0] += next(durations[name])

    quickest = timing.quickest_interleaved({"a": lambda: call("a"), "b": lambda: call("b")}, repeats=3)
    # One warm-up call each, then three rounds of a then b.
    assert calls == ["a", "b"] + ["a", "b"] * 3
    # The warm-up calls (3.0 and 5.0) do not count: a then took 1, 2, 3 and b 7, 4, 5.
    assert quickest == {"a": 1.0, "b": 4.0}
    # One call alone: its warm-up takes a's next 1.0, then 2 and 3.
    assert timing.quickest_seconds(lambda: call("a"), repeats=2) == 2.0
