import pickle
import threading

from wakeml.simulator.cache import LruCache


def _counting(cache, key, builds):
    def build():
        builds.append(key)
        return f"value of {key}"

    return cache.get(key, build)


def test_a_value_is_built_once_while_it_is_kept():
    cache, builds = LruCache(2), []
    assert _counting(cache, "a", builds) == "value of a"
    assert _counting(cache, "a", builds) == "value of a"
    assert builds == ["a"] and len(cache) == 1


def test_the_least_recently_used_value_goes_first():
    cache, builds = LruCache(2), []
    for key in ("a", "b", "a", "c", "a", "b"):
        _counting(cache, key, builds)
    # "a" was used before "c" arrived, so "b" was evicted, and rebuilt at the end
    assert builds == ["a", "b", "c", "b"] and len(cache) == 2


def test_a_capacity_of_zero_keeps_nothing():
    cache, builds = LruCache(0), []
    _counting(cache, "a", builds)
    _counting(cache, "a", builds)
    assert builds == ["a", "a"] and len(cache) == 0


def test_threads_missing_one_key_all_get_the_value_kept_first():
    cache, started = LruCache(4), threading.Barrier(4)
    got = []

    def build():
        return object()  # a distinct object per build: which one is kept is visible

    def run():
        started.wait()
        got.append(cache.get("a", build))

    threads = [threading.Thread(target=run) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    kept = cache.get("a", build)
    assert len(cache) == 1 and len(got) == 4 and all(value is kept for value in got)
    restored = pickle.loads(pickle.dumps(LruCache(3)))  # a lock is not pickled; a new one is made
    assert restored.get("b", lambda: 2) == 2 and len(restored) == 1
