"""tactile_grasp._arrays.BoundedCache: built once per key, least recently used evicted."""

from tactile_grasp._arrays import BoundedCache


def test_builds_once_per_key_and_evicts_the_least_recently_used():
    calls = []

    def build(x):
        calls.append(x)
        return [x]

    c = BoundedCache(2)
    a = c.fetch("a", build, 1)
    assert c.fetch("a", build, 99) is a and calls == [1]  # cached: not rebuilt
    c.fetch("b", build, 2)
    assert c.fetch("a", build, 99) is a  # a used again: b is now the oldest
    c.fetch("c", build, 3)  # over the limit: b goes, a and c stay
    assert list(c) == ["a", "c"] and calls == [1, 2, 3]
    assert c.fetch("a", build, 99) is a
    assert c.fetch("b", build, 4) == [4]  # rebuilt after its eviction
    assert len(c) == 2


def test_a_value_in_use_survives_any_number_of_other_keys():
    # the per-dead-mask fills of the frames in flight must not be forgotten because
    # other masks passed through (results would then depend on history)
    c = BoundedCache(4)
    keep = c.fetch("hold", list)
    for k in range(100):
        c.fetch(k, list)
        assert c.fetch("hold", list) is keep
