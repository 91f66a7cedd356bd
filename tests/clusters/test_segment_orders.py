"""Stored farthest-point orders (planning/clusters/segment_orders.py): the same clusters as computing them."""

from dataclasses import replace

import numpy as np
import pytest

from planning.clusters import BehaviourClusters, ClusterConfig
from planning.clusters.arc_library import arc_library
from planning.clusters.segment_orders import (
    SHIPPED_DIR,
    cache_directory,
    load_orders,
    orders_file,
    orders_key,
    save_orders,
)
from planning.primitive_planner import PLANNER_CLUSTERS
from planning.primitives.library import PrimitiveLibrary, default_library_path

LIB = arc_library()
CONFIG = ClusterConfig(start_step_s=0.3)


def _same_segments(a: BehaviourClusters, b: BehaviourClusters) -> None:
    for si in range(len(LIB.speed_bins_mps)):
        for ci in range(len(LIB.curvature_bins_per_m)):
            x, y = a.segments(si, ci), b.segments(si, ci)
            for field in ("states", "primitives", "start_offset_s", "generation_index"):
                assert getattr(x, field).tobytes() == getattr(y, field).tobytes(), (si, ci, field)
            assert (x.generated, x.no_continuation) == (y.generated, y.no_continuation)


def test_orders_computed_once_are_taken_from_the_cache_the_next_time(tmp_path):
    first = BehaviourClusters(LIB, CONFIG)
    assert first.warm_up(tmp_path) == "computed"
    assert len(list(tmp_path.glob("*.npz"))) == 1
    again = BehaviourClusters(LIB, CONFIG)
    assert again.warm_up(tmp_path) == "cache"
    _same_segments(first, again)
    assert again.warm_up(tmp_path) == "built"  # every bin built: nothing to read


def test_the_key_follows_the_primitives_and_the_generation_fields_only():
    key = orders_key(LIB, CONFIG)
    assert orders_key(LIB, CONFIG.model_copy(update={"max_candidates": 10, "include_start_point": True})) == key
    assert orders_key(LIB, CONFIG.model_copy(update={"dedup_tolerance_m": 0.1})) != key
    states = LIB.states.copy()
    states[3, 5, 0] += 1e-9
    assert orders_key(replace(LIB, states=states), CONFIG) != key


def test_a_file_of_another_key_or_a_stale_order_is_not_used(tmp_path):
    key = orders_key(LIB, CONFIG)
    computed = BehaviourClusters(LIB, CONFIG)
    computed.warm_up()
    orders = computed.selection_orders()
    save_orders(orders_file(tmp_path, "library", key), "another key", orders)
    assert load_orders(orders_file(tmp_path, "library", key), key) is None
    stale = {b: (o[::-1], n) for b, (o, n) in orders.items()}  # does not start with the first generated
    save_orders(orders_file(tmp_path, "library", key), key, stale)
    fresh = BehaviourClusters(LIB, CONFIG)
    assert fresh.warm_up(tmp_path) == "computed"  # refused, computed, and the file written anew
    _same_segments(computed, fresh)
    assert BehaviourClusters(LIB, CONFIG).warm_up(tmp_path) == "cache"


def test_a_cache_that_cannot_be_written_is_no_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert BehaviourClusters(LIB, CONFIG).warm_up(blocker / "cache") == "computed"


def test_the_cache_directory_comes_from_the_environment():
    assert cache_directory({}) is None
    assert str(cache_directory({"CACHE_DIRECTORY": "/var/cache/offroad-pilot"})) == "/var/cache/offroad-pilot"
    assert str(cache_directory({"OFFROAD_CACHE_DIR": "/a", "CACHE_DIRECTORY": "/b"})) == "/a"


@pytest.fixture(scope="module")
def tracked():
    return PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")


def test_the_shipped_library_has_its_orders_shipped(tracked):
    key = orders_key(tracked, PLANNER_CLUSTERS)
    stored = load_orders(orders_file(SHIPPED_DIR, "tracked", key), key)
    assert stored is not None, "the shipped orders are not the shipped library's: offroad primitives segments --vehicle tracked"
    assert len(stored) == len(tracked.speed_bins_mps) * len(tracked.curvature_bins_per_m)


def test_the_shipped_orders_are_the_computed_ones(tracked):
    shipped = BehaviourClusters(tracked, PLANNER_CLUSTERS)
    assert shipped.warm_up() == "shipped"
    computed = BehaviourClusters(tracked, PLANNER_CLUSTERS)  # segments() alone computes the order
    for bin_ in [(2, 2), (8, 0), (0, 4)]:
        x, y = shipped.segments(*bin_), computed.segments(*bin_)
        assert x.states.tobytes() == y.states.tobytes() and np.array_equal(x.generation_index, y.generation_index)
