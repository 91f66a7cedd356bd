"""`offroad train`: batches of consecutive samples that share stacks, a run that resumes exactly,
early stopping, the time budget, and the errors a user meets — on the shared MANNED dataset
(tests/conftest.py: one ~45 s `base` run, 10 s blocks, every 3rd held out)."""

from __future__ import annotations

import json
import shutil
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from lab.dataset.dataset_files import DatasetFiles
from lab.training.batches import batch_inputs, consecutive_chunks, mirror_frames, mirror_points
from lab.training.cnn_lstm import CnnLstm
from lab.training.inference import constant_velocity, forward_batch, predict
from lab.training.metrics import ade_fde, displacement_errors
from lab.training.model_file import load_model
from lab.training.train_config import TrainConfig
from lab.training.trainer import Trainer, TrainingError, build_model
from offroad.main import main
from planning.prediction.predictor_config import PredictorConfig

TINY = dict(width=4, feature_dim=16, lstm_hidden=16, normalisation_frames=32, chunk_len=4, chunks_per_batch=4)


def test_chunks_are_runs_of_consecutive_frames_cut_every_L_from_the_offset():
    # run 0: frames 10..19 (10 samples), run 1: frames 3..5; sample ids 0..12
    ds = SimpleNamespace(samples={"run": np.array([0] * 10 + [1] * 3), "frame": np.r_[np.arange(10, 20), 3, 4, 5]})
    chunks = consecutive_chunks(ds, np.arange(13), chunk_len=4, offset=1)
    # run 0 cut at positions 1, 5, 9 -> [0] [1..4] [5..8] [9]; run 1 is shorter than L: whole
    assert [c.tolist() for c in chunks] == [[0], [1, 2, 3, 4], [5, 6, 7, 8], [9], [10, 11, 12]]
    # a gap in the frames (a dropped sample) also cuts: frames 10, 11, 13
    ds2 = SimpleNamespace(samples={"run": np.zeros(3, int), "frame": np.array([10, 11, 13])})
    assert [c.tolist() for c in consecutive_chunks(ds2, np.arange(3), 8)] == [[0, 1], [2]]


def test_shared_stack_batches_equal_encoding_every_sample_alone(manned_dataset):
    ds = manned_dataset
    samples = consecutive_chunks(ds, ds.indices("train"), 8)[1]
    inputs = batch_inputs(ds, samples, [0, 1, 2, 3])
    # 8 consecutive samples with T = 5 need 8 + 5 − 1 = 12 distinct stacks, not 40
    assert len(samples) == 8 and inputs.frames.shape == (12, 4, 128, 128) and inputs.gather.shape == (8, 5)
    torch.manual_seed(0)
    model = CnnLstm(PredictorConfig(width=4, feature_dim=16, lstm_hidden=16)).eval()
    with torch.inference_mode():
        shared = forward_batch(model, ds, samples, inputs=inputs)
        alone = model(torch.from_numpy(ds.stacks(samples)))
    np.testing.assert_allclose(shared.numpy(), alone.numpy(), atol=1e-5)


def test_mirroring_flips_rows_and_negates_y():
    frames = np.arange(2 * 1 * 4 * 3, dtype=np.float32).reshape(2, 1, 4, 3)
    m = mirror_frames(frames)
    assert m[0, 0, 0].tolist() == frames[0, 0, 3].tolist()  # row 0 <- row ny − 1 = 3
    np.testing.assert_array_equal(mirror_frames(m), frames)
    assert mirror_points(np.array([[1.0, 2.0]])).tolist() == [[1.0, -2.0]]


def test_errors_and_the_constant_velocity_baseline(manned_dataset):
    ds = manned_dataset
    idx = ds.indices("validation")
    cv = constant_velocity(ds, idx)
    hist = ds.samples["history_xy"][idx].astype(np.float64)
    # point k (k = 1 … 60) = last position + k · (mean step of the last 5): 0.1 s steps
    step = (hist[:, -1] - hist[:, -6]) / 5
    np.testing.assert_allclose(cv[:, 59], hist[:, -1] + 60 * step, atol=1e-9)
    ade, fde = displacement_errors(cv, ds.samples["future_xy"][idx])
    assert np.all(fde >= 0) and ade_fde(cv, ds.samples["future_xy"][idx]) == pytest.approx((ade.mean(), fde.mean()))
    # a prediction equal to the truth: zero
    truth = ds.samples["future_xy"][idx]
    assert ade_fde(truth, truth) == (0.0, 0.0)
    with pytest.raises(ValueError, match=r"must both be \(N, H, 2\)"):
        ade_fde(truth[:, :10], truth)


def _train(ds, out, **kw):
    return Trainer(ds, out, TrainConfig(**{**TINY, **kw}), progress=False)


def test_a_resumed_run_continues_exactly_as_an_uninterrupted_one(manned_dataset, tmp_path):
    straight = _train(manned_dataset, tmp_path / "a", epochs=2, patience=5, min_improvement_m=0.0)
    straight.run()
    first = _train(manned_dataset, tmp_path / "b", epochs=1, patience=5, min_improvement_m=0.0)
    first.run()
    # resumed naming every channel (what `offroad eval` does) where the first run left them None: the same run
    resumed = _train(manned_dataset, tmp_path / "b", epochs=2, patience=5, min_improvement_m=0.0,
                     channels=list(manned_dataset.channels))
    resumed.run(resume=True)
    a = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=False)
    b = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=False)
    assert a["state"]["epoch"] == b["state"]["epoch"] == 2
    for k, v in a["model"].items():
        assert torch.equal(v, b["model"][k]), k
    assert [h["val_ade_m"] for h in a["state"]["history"]] == [h["val_ade_m"] for h in b["state"]["history"]]


def test_the_best_epochs_model_is_saved_with_its_validation_ade(manned_dataset, tmp_path):
    metrics = _train(manned_dataset, tmp_path, epochs=2, patience=5).run()
    model, saved = load_model(tmp_path / "model.pt", expect=PredictorConfig(width=4))
    idx = manned_dataset.indices("validation")
    # the ADE in the file is that of the weights in the file, recomputed here on the validation split
    ade, fde = ade_fde(predict(model, manned_dataset, idx), manned_dataset.samples["future_xy"][idx])
    assert saved["val_ade_m"] == pytest.approx(ade, abs=1e-5) and saved["val_fde_m"] == pytest.approx(fde, abs=1e-5)
    assert metrics["val_ade_m"] == saved["val_ade_m"]
    history = json.loads((tmp_path / "history.json").read_text())
    assert len(history) == 2 and saved["epoch"] == 1 + int(np.argmin([h["val_ade_m"] for h in history]))
    # channels normalised with the training set's statistics (elevation in m: mean of the ground heights)
    assert model.config.channel_std is not None and all(s > 0 for s in model.config.channel_std)


def test_early_stopping_and_the_time_budget(manned_dataset, tmp_path):
    # a learning rate of 1e-12 changes nothing: epoch 1 is the best (from ∞), 2 and 3 do not improve by
    # 1 mm, so patience 2 stops after epoch 3 of 10
    m = _train(manned_dataset, tmp_path / "p", epochs=10, patience=2, learning_rate=1e-12).run()
    assert (m["epoch"], m["stopped_by"]) == (1, "patience")
    history = json.loads((tmp_path / "p" / "history.json").read_text())
    assert len(history) == 3
    # lr_patience 1: halved after each epoch without improvement (the lr shown is the one the epoch ran with)
    assert [h["lr"] for h in history] == [1e-12, 1e-12, 0.5e-12]
    m = _train(manned_dataset, tmp_path / "q", epochs=10, patience=4, lr_patience=2, learning_rate=1e-12).run()
    # lr_patience 2: epochs 2 and 3 miss, the lr halves once after epoch 3; epoch 5 ends patience 4
    history = json.loads((tmp_path / "q" / "history.json").read_text())
    assert [h["lr"] for h in history] == [1e-12, 1e-12, 1e-12, 0.5e-12, 0.5e-12] and m["stopped_by"] == "patience"
    # a budget of 0.6 ms: the first epoch passes it
    m = _train(manned_dataset, tmp_path / "t", epochs=10, max_minutes=1e-5).run()
    assert m["stopped_by"] == "max_minutes" and len(json.loads((tmp_path / "t" / "history.json").read_text())) == 1


def test_the_target_can_be_the_recorded_future(manned_dataset, tmp_path):
    trainer = _train(manned_dataset, tmp_path, target="future", epochs=1)
    model = build_model(manned_dataset, trainer.config, trainer.train_idx)
    # the output bias starts at the mean of the target: here the recorded futures, not the labels
    mean_future = manned_dataset.samples["future_xy"][trainer.train_idx].astype(np.float64).mean(axis=0).reshape(-1)
    np.testing.assert_allclose(model.out.bias.detach().numpy(), mean_future, atol=1e-4)
    trainer.run()


def test_the_history_lstm_baseline_trains_on_the_ego_track_alone(manned_dataset, tmp_path):
    m = _train(manned_dataset, tmp_path, model="history_lstm", epochs=1).run()
    model, _ = load_model(tmp_path / "model.pt")
    assert model.kind == "history_lstm" and m["val_ade_m"] > 0


def test_train_cli_end_to_end_and_its_errors(manned_dataset, tmp_path, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text("width = 4\nfeature_dim = 16\nlstm_hidden = 16\nnormalisation_frames = 32\n")
    out = tmp_path / "run"
    args = ["train", str(manned_dataset.root), "--out", str(out), "--config", str(cfg), "--epochs", "1",
            "--drop-channel", "potential", "--no-progress"]
    assert main(args) == 0
    model, metrics = load_model(out / "model.pt")
    assert model.config.channels == ["elevation_m", "roughness_m2", "momentum"]
    assert json.loads((out / "metrics.json").read_text())["val_ade_m"] == metrics["val_ade_m"]
    assert "validation ADE" in capsys.readouterr().out
    # the same --out again without --resume: refused, the checkpoint kept
    assert main(args) == 2
    assert "checkpoint.pt exists: pass --resume" in capsys.readouterr().err
    # with --force: a new run in its place, each file replaced whole, no temporary name left
    (out / "metrics.json").write_text("an earlier run's")
    assert main([*args, "--force"]) == 0
    assert json.loads((out / "metrics.json").read_text())["val_ade_m"] == load_model(out / "model.pt")[1]["val_ade_m"]
    assert not [p.name for p in out.iterdir() if ".tmp" in p.name or p.name.endswith(".part")]
    # resumed with other settings: refused, naming them
    assert main([*args[:-3], "--drop-channel", "momentum", "--resume", "--no-progress"]) == 2
    assert "trained with other settings — channels" in capsys.readouterr().err
    assert main(["train", str(manned_dataset.root), "--out", str(tmp_path / "x"), "--drop-channel", "colour"]) == 2
    assert "--drop-channel colour: the dataset's channels are elevation_m" in capsys.readouterr().err
    assert main(["train", str(manned_dataset.root), "--out", str(tmp_path / "y"), "--resume"]) == 2
    assert "nothing to resume" in capsys.readouterr().err


def test_mirroring_is_refused_on_a_grid_not_centred_on_the_ego(manned_dataset, tmp_path):
    copy = tmp_path / "ds"
    shutil.copytree(manned_dataset.root, copy)
    m = json.loads((copy / "manifest.json").read_text())
    m["map_origin_m"] = [-10.0, -20.0]
    (copy / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(TrainingError, match="not symmetric about the ego's x axis"):
        _train(DatasetFiles(copy), tmp_path / "out")
    _train(DatasetFiles(copy), tmp_path / "out", mirror=False)  # without mirroring it trains


def test_a_gradient_clipped_to_a_tiny_norm_barely_moves_the_weights(manned_dataset, tmp_path):
    # Adam divides by √v: a gradient scaled to norm 1e-12 meets its ε = 1e-8, so each step moves a weight by
    # at most lr · 1e-12 / 1e-8 = 1e-7 instead of ~lr = 1e-3 — over the epoch's ~10 batches the clipped run
    # stays within 1e-5 of its start, the unclipped one moves by more than 1e-4 (no weight decay: Adam adds
    # it to the gradient after the clip, and normalised it moves every weight by ~lr)
    def moved(name, **kw):
        trainer = _train(manned_dataset, tmp_path / name, epochs=1, weight_decay=0.0, **kw)
        torch.manual_seed(trainer.config.seed)  # the trainer's own start (Trainer.run seeds, then builds)
        start = build_model(manned_dataset, trainer.config, trainer.train_idx).state_dict()
        trainer.run()
        end = torch.load(tmp_path / name / "checkpoint.pt", weights_only=False)["model"]
        return max(float((end[k] - v).abs().max()) for k, v in start.items() if v.dtype.is_floating_point)

    assert moved("clipped", gradient_clip_norm=1e-12) < 1e-5
    assert moved("free") > 1e-4
    # the clip is a training setting: a resume with another one is refused, naming it
    with pytest.raises(TrainingError, match="gradient_clip_norm: 1e-12 there, 0.5 now"):
        _train(manned_dataset, tmp_path / "clipped", epochs=2, weight_decay=0.0,
               gradient_clip_norm=0.5).run(resume=True)


def test_m_h_can_be_trained_as_slopes(manned_dataset, tmp_path):
    trainer = _train(manned_dataset, tmp_path, epochs=1, slope_channels=["elevation_m"])
    model = build_model(manned_dataset, trainer.config, trainer.train_idx)
    assert model.config.slope_channels == ["elevation_m"]
    # its normalisation is that of the slopes: recomputed here from the same seeded draw of frames
    from lab.training.inference import channel_index
    from lab.training.trainer import channel_statistics
    mean, std = channel_statistics(manned_dataset, trainer.train_idx, channel_index(manned_dataset, ["elevation_m"]),
                                   trainer.config.normalisation_frames, np.random.default_rng([trainer.config.seed, 7]),
                                   None, [True])
    assert model.config.channel_mean[0] == pytest.approx(mean[0]) and model.config.channel_std[0] == pytest.approx(std[0])
    # base is gentle ground: its slopes are centimetres per 0.5 m cell, not the metres of its heights
    assert 0.0 < mean[0] < 0.2
    trainer.run()
    assert load_model(tmp_path / "model.pt")[0].config.slope_channels == ["elevation_m"]
    # an ablation without M_h drops its slope too; a slope of a channel the dataset lacks is refused
    no_h = _train(manned_dataset, tmp_path / "no_h", slope_channels=["elevation_m"],
                  channels=["roughness_m2", "potential", "momentum"])
    assert build_model(manned_dataset, no_h.config, no_h.train_idx).config.slope_channels == []
    with pytest.raises(TrainingError, match="slope_channels colour: the dataset's channels are elevation_m"):
        build_model(manned_dataset, _train(manned_dataset, tmp_path / "c", slope_channels=["colour"]).config,
                    trainer.train_idx)
    # the forward form's normalisation is that of the signed rise along x: a mean near 0 (base's climbs and
    # descents about cancel), a spread of centimetres per cell
    fwd = _train(manned_dataset, tmp_path / "fwd", slope_channels=["elevation_m"], slope_form="forward")
    fwd_model = build_model(manned_dataset, fwd.config, fwd.train_idx)
    assert fwd_model.config.slope_form == "forward"
    mean_f, std_f = channel_statistics(manned_dataset, fwd.train_idx, channel_index(manned_dataset, ["elevation_m"]),
                                       fwd.config.normalisation_frames, np.random.default_rng([fwd.config.seed, 7]),
                                       None, [True], "forward")
    assert fwd_model.config.channel_mean[0] == pytest.approx(mean_f[0])
    assert fwd_model.config.channel_std[0] == pytest.approx(std_f[0])
    assert abs(mean_f[0]) < mean[0]  # signed rises cancel where magnitudes add up
    assert 0.0 < std_f[0] < 0.2
