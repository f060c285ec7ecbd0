"""tactile_grasp._arrays.BoundedCache: built once per key, forgotten past its limit."""

from tactile_grasp._arrays import BoundedCache


def test_builds_once_per_key_and_clears_past_the_limit():
    calls = []

    def build(x):
        calls.append(x)
        return [x]

    c = BoundedCache(2)
    a = c.fetch("a", build, 1)
    assert c.fetch("a", build, 99) is a and calls == [1]  # cached: not rebuilt
    c.fetch("b", build, 2)
    c.fetch("c", build, 3)  # 3 entries now: above the limit of 2
    assert len(c) == 3
    c.fetch("d", build, 4)  # the full cache is forgotten, then d is built
    assert list(c) == ["d"] and calls == [1, 2, 3, 4]
    assert c.fetch("a", build, 5) == [5]  # rebuilt after the clear
