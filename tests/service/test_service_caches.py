"""Caches bounded in bytes: what an entry is measured at, and what goes first."""

from __future__ import annotations

import sys

import numpy as np
from uavplan.planner.scenario import load_scenario
from uavplan.service.caches import ByteBudgetCache, deep_sizeof
from uavplan.service.parsing import ScenarioCache


def test_sizes_count_buffers_and_each_object_once():
    heights = np.zeros((1000, 500))
    assert heights.nbytes <= deep_sizeof(heights) < heights.nbytes + 1024
    assert deep_sizeof(heights[:10]) < 1024  # a view holds no buffer of its own
    floats = [float(i) + 0.5 for i in range(1000)]
    one_list = sys.getsizeof(floats) + 1000 * sys.getsizeof(0.5)
    assert deep_sizeof(floats) == one_list
    assert deep_sizeof([floats, floats]) == sys.getsizeof([floats, floats]) + one_list


def test_least_recently_used_go_first_once_over_budget():
    cache = ByteBudgetCache(budget=3000, sizeof=len)
    for key in "abc":
        cache.put(key, b"x" * 1000)
    assert cache.bytes == 3000 and len(cache) == 3
    assert cache.get("a") is not None  # now b is the least recently used
    cache.put("d", b"x" * 1500)
    assert cache.get("b") is None and cache.get("c") is None
    assert cache.get("a") is not None and cache.get("d") is not None
    assert cache.bytes == 2500
    cache.put("huge", b"x" * 3001)  # larger than the whole budget: not kept
    assert cache.get("huge") is None and cache.bytes == 2500
    cache.put("a", b"x" * 10)  # replacing an entry counts the new size only
    assert cache.bytes == 1510


def test_scenario_cache_keeps_scenarios_without_their_terrain():
    scenario = load_scenario("paper-table3")
    assert scenario.terrain_map.heights.nbytes > 10_000  # rasterised now
    cache = ScenarioCache(budget=1 << 20)
    key = ScenarioCache.key(scenario.model_dump(mode="json"))
    cache.put(key, scenario)
    kept = cache.get(key)
    assert "terrain_map" not in kept.__dict__
    assert 0 < cache.bytes < scenario.terrain_map.heights.nbytes
