"""[planner] weight_mode and model: the paper's planner is built only where it can run, and a model that
cannot drive it is refused at start, naming the key."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from lab.training.result_models import result_model
from vehicle.runtime.build import adaptive_weights, human_like_planner
from vehicle.runtime.runtime_config import PlannerConfig, RouteConfig, RuntimeConfig


def _config(**planner) -> RuntimeConfig:
    return RuntimeConfig(route=RouteConfig(file="route.gpx"), planner=PlannerConfig(**planner))


def test_adaptive_weights_where_maps_exist_and_refused_without():
    assert adaptive_weights(_config(), maps=True)  # the default, auto: adaptive where there are maps …
    assert not adaptive_weights(_config(), maps=False)  # … and fixed without: nothing to predict from
    assert not adaptive_weights(_config(weight_mode="fixed"), maps=True)
    assert not adaptive_weights(_config(weight_mode="adaptive", kind="route"), maps=True)  # the route planner has no weights
    with pytest.raises(ValueError, match=r"weight_mode = 'adaptive' needs the perception maps .*\[lidar\] source"):
        adaptive_weights(_config(weight_mode="adaptive"), maps=False)


def test_a_model_that_cannot_drive_the_planner_is_refused():
    inner = SimpleNamespace(learner_sample=-1)  # the primitive planner's one member the learner sets; a model
    # that cannot drive the planner is refused before it is touched
    for name in ("history_lstm", "full"):  # a torch file, even of the right network: the vehicle runs ONNX
        with pytest.raises(ValueError, match=r"\[planner\] model .*\.pt: not an exported ONNX directory"):
            human_like_planner(_config(weight_mode="adaptive", model=result_model(name)), inner)
    cfg = _config(weight_mode="adaptive")
    cfg = cfg.model_copy(update={"maps": cfg.maps.model_copy(update={"grid": cfg.maps.grid.model_copy(
        update={"cell_m": cfg.maps.grid.cell_m * 2})})})
    with pytest.raises(ValueError, match=r"made for maps of \(\d+, \d+\) cells, \[maps\] gives"):
        human_like_planner(cfg, inner)
    planner = human_like_planner(_config(weight_mode="adaptive"), inner)  # the shipped ONNX export
    try:
        assert planner.channels == ["elevation_m", "roughness_m2", "potential", "momentum"]
        assert planner.learner.threaded  # its own thread, as the paper's
        assert inner.learner_sample == 0  # the default learner weighs the selectable candidates only
    finally:
        planner.close()
