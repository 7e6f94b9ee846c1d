import itertools
from collections import Counter

import pytest

from wakeml.bench import timing


def test_quickest_interleaved_times_each_in_turn_in_balanced_orders_and_keeps_each_ones_quickest(
    monkeypatch,
):
    clock = [0.0]
    monkeypatch.setattr(timing.time, "perf_counter", lambda: clock[0])
    calls: list[str] = []
    # Each call takes the next of its own durations on the fake clock.
    durations = {"a": itertools.cycle([3.0, 1.0, 2.0]), "b": itertools.cycle([5.0, 7.0, 4.0])}

    def call(name: str) -> None:
        calls.append(name)
        clock[0] += next(durations[name])

    quickest = timing.quickest_interleaved({"a": lambda: call("a"), "b": lambda: call("b")}, repeats=3)
    # One warm-up call each, then three rounds in the balanced orders of two calls.
    assert calls == ["a", "b", "a", "b", "b", "a", "a", "b"]  # warm-ups; rounds a b, b a, a b
    # The warm-up calls (3.0 and 5.0) do not count: a then took 1, 2, 3 and b 7, 4, 5.
    assert quickest == {"a": 1.0, "b": 4.0}
    # One call alone: its warm-up takes a's next 1.0, then 2 and 3.
    assert timing.quickest_seconds(lambda: call("a"), repeats=2) == 2.0


@pytest.mark.parametrize("count", [1, 2, 3, 5, 8])
def test_each_call_follows_each_other_equally_often_over_the_balanced_rounds(count):
    rounds = count if count % 2 == 0 else 2 * count
    orders = timing.round_orders(count, rounds)
    assert all(sorted(order) == list(range(count)) for order in orders)
    follows = Counter((order[i], order[i + 1]) for order in orders for i in range(count - 1))
    expected = {(a, b): 1 if count % 2 == 0 else 2 for a in range(count) for b in range(count) if a != b}
    assert dict(follows) == expected
    assert timing.round_orders(count, 2 * rounds) == orders + orders  # then repeated


def test_machine_description_names_the_cpu_generation_and_the_vector_instructions(monkeypatch, tmp_path):
    cpuinfo = tmp_path / "cpuinfo"
    first = (
        "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\n"
    )
    # A second processor's block of another generation must not be read.
    cpuinfo.write_text(first + "\nprocessor\t: 1\ncpu family\t: 25\nmodel\t\t: 1\nmodel name\t: Other\n")
    monkeypatch.setattr(timing, "Path", lambda _: cpuinfo)
    monkeypatch.setattr(timing.torch.backends.cpu, "get_cpu_capability", lambda: "AVX512")
    described = timing.machine_description()
    assert described.startswith("AMD EPYC (family 26 model 2, AVX512), ")
    assert f"torch {timing.torch.__version__}" in described


def test_machine_description_without_cpuinfo_still_names_the_vector_instructions(monkeypatch, tmp_path):
    monkeypatch.setattr(timing, "Path", lambda _: tmp_path / "missing")
    monkeypatch.setattr(timing.torch.backends.cpu, "get_cpu_capability", lambda: "DEFAULT")
    assert "(DEFAULT)" in timing.machine_description()
