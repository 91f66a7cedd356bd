"""What the simulated human's driving reveals of its weights (lab/evaluation/human_identifiability.py):
the maximum-likelihood fit of Boltzmann choices, each weight's influence, and the re-made decisions of a
real collection run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lab.evaluation.human_identifiability import (
    HumanChoices,
    choice_log_likelihood,
    collection_configs,
    maximum_likelihood_weights,
    run_choices,
    weight_influence,
)


def _boltzmann(costs, w, temperature, rng):
    z = -(costs @ w) / temperature
    p = np.exp(z - z.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    return np.array([rng.choice(len(q), p=q) for q in p])


def test_the_maximum_likelihood_weights_of_boltzmann_choices_are_the_weights_that_made_them():
    rng = np.random.default_rng(7)
    costs = rng.uniform(0.0, 1.0, size=(600, 13, 4))  # 600 decisions among 13 lanes, costs O(1)
    w = np.array([0.1, 0.6, 0.2, 0.1])
    choices = HumanChoices("rough", costs, _boltzmann(costs, w, 0.05, rng), np.tile(w, (600, 1)), 0.05)
    fit = maximum_likelihood_weights(choices)
    # 600 choices at T = 0.05 (a lane 0.1 dearer is e⁻² as likely): the fit is within a few hundredths
    assert fit.sum() == pytest.approx(1.0)
    assert np.abs(fit - w).max() < 0.05
    assert int(np.argmax(fit)) == 1
    # and it is a maximum: the likelihood there is above the true weights' (the sample's own optimum)
    assert choice_log_likelihood(fit, choices)[0] >= choice_log_likelihood(w, choices)[0] - 1e-9


def test_the_likelihood_gradient_is_the_derivative_of_the_likelihood():
    rng = np.random.default_rng(3)
    costs = rng.uniform(0.0, 1.0, size=(20, 5, 4))
    choices = HumanChoices("base", costs, rng.integers(0, 5, 20), np.full((20, 4), 0.25), 0.1)
    w = np.array([0.3, 0.2, 0.4, 0.1])
    _, g = choice_log_likelihood(w, choices)
    h = 1e-6
    numeric = [(choice_log_likelihood(w + h * e, choices)[0] - choice_log_likelihood(w - h * e, choices)[0]) / (2 * h)
               for e in np.eye(4)]
    assert np.allclose(g, numeric, atol=1e-6)


def test_influence_is_weight_times_the_spread_of_its_cost_under_the_choice_over_temperature():
    # two lanes: J_h 0 and 0.1, all else equal; hidden w = (1, 0, 0, 0), T = 0.05 → logits (0, −2):
    # P = (1, e⁻²) / (1 + e⁻²) = (0.881, 0.119); std J_h = 0.1·√(0.881·0.119) = 0.0324; × 1 / 0.05 = 0.648
    costs = np.array([[[0.0, 0.3, 0.2, 0.1], [0.1, 0.3, 0.2, 0.1]]])
    choices = HumanChoices("ramp", costs, np.array([0]), np.array([[1.0, 0.0, 0.0, 0.0]]), 0.05)
    p1 = 1.0 / (1.0 + np.exp(-2.0))
    influence = weight_influence(choices)
    assert influence[0] == pytest.approx(0.1 * np.sqrt(p1 * (1 - p1)) / 0.05)  # 0.648
    # J_r, J_Γ, J_s are the same on both lanes: their weights cannot show (0 however large they are)
    assert influence[1:] == pytest.approx([0.0, 0.0, 0.0])


def test_padded_lanes_never_count():
    costs = np.array([[[0.0, 0, 0, 0], [1.0, 0, 0, 0], [np.inf] * 4]])  # the third lane is padding
    choices = HumanChoices("base", costs, np.array([0]), np.array([[1.0, 0, 0, 0]]), 1.0)
    ll, _ = choice_log_likelihood(np.array([1.0, 0, 0, 0]), choices)
    assert ll == pytest.approx(-np.log(1 + np.exp(-1.0)))  # P = 1 / (1 + e⁻¹) between the two real lanes


def test_a_collection_runs_decisions_are_re_made_on_its_terrain(manned_collection):
    sim, human = collection_configs(manned_collection)
    assert sim.terrain.extent_m == 200.0  # the fixture's sim.toml, named in collection.json
    entry = json.loads((manned_collection / "collection.json").read_text())["runs"][0]
    choices = run_choices(entry, sim, human)
    # every logged decision is found in the re-made lane family (13 lanes × the blend lengths left)
    assert (len(choices), choices.unmatched) == (entry["decisions"], 0) and len(choices) > 50
    assert choices.costs.shape[1:] == (2 * len(human.lateral_offsets_m), 4)
    assert np.allclose(choices.hidden.sum(axis=1), 1.0)
    # re-made right, the lanes taken are far likelier under the hidden weights than chance (1 in 26)
    ll, _ = choice_log_likelihood(choices.hidden[0], choices)
    assert ll > np.log(1 / 26) + 1.0


def test_an_older_collection_names_its_configuration_in_the_command(tmp_path):
    sim_toml = tmp_path / "sim.toml"
    sim_toml.write_text("[terrain]\nextent_m = 150.0\n")
    (tmp_path / "collection.json").write_text(json.dumps(
        {"runs": [], "command": f"offroad collect --scenarios base --minutes 1 --seed 0 --config {sim_toml}"}))
    sim, human = collection_configs(tmp_path)
    assert sim.terrain.extent_m == 150.0 and human.temperature == 0.05  # no --human: the defaults
