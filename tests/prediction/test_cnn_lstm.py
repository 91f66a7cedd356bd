"""The CNN-LSTM: shapes, eq. 8's loss, cached per-stack encodings equal to the full forward pass, and
model files refused for other inputs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lab.training.cnn_lstm import CnnLstm, trajectory_loss
from lab.training.model_file import ModelFileError, load_model, save_model
from lab.training.onnx_export import export_onnx
from lab.training.torch_backend import TorchBackend
from offroad.main import main
from planning.prediction.predictor_config import PredictorConfig
from planning.prediction.streaming_predictor import StreamingPredictor

SMALL = PredictorConfig(history_steps=3, horizon_steps=60, map_shape=(128, 128), width=8, feature_dim=32,
                        lstm_hidden=32, channel_mean=[0.0, 0.001, 0.2, 0.5], channel_std=[0.5, 0.002, 0.3, 0.5])


def _model(seed=0) -> CnnLstm:
    torch.manual_seed(seed)
    return CnnLstm(SMALL).eval()


def test_forward_maps_T_stacks_to_H_points():
    m = _model()
    x = torch.randn(2, 3, 4, 128, 128, generator=torch.Generator().manual_seed(1))
    assert m(x).shape == (2, 60, 2)  # 2H outputs as H (x, y) points


def test_loss_is_the_mean_point_distance_of_eq_8():
    label = torch.zeros(1, 2, 2)
    pred = torch.tensor([[[3.0, 4.0], [0.0, 1.0]]])  # distances 5 and 1 -> mean 3
    assert trajectory_loss(pred, label).item() == pytest.approx(3.0)


def test_streaming_with_cached_encodings_equals_the_full_forward_pass():
    m = _model()
    rng = np.random.default_rng(2)
    frames = rng.normal(size=(6, 4, 128, 128)).astype(np.float32)
    s = StreamingPredictor(TorchBackend(m, threads=2))
    outs = [s.step(f, k * 100_000_000) for k, f in enumerate(frames)]
    assert outs[0] is None and outs[1] is None  # T = 3: nothing before the third stack
    with torch.inference_mode():
        for k in range(2, 6):  # tick k sees stacks k-2, k-1, k
            full = m(torch.from_numpy(frames[None, k - 2:k + 1]))[0].numpy()
            np.testing.assert_allclose(outs[k], full, rtol=1e-5, atol=1e-6)
    # a bad stack is counted, breaks the sequence (cache cleared), never raises
    assert s.step(np.full((4, 128, 128), np.nan, np.float32), 0) is None and s.rejected == 1
    assert s.step(np.zeros((3, 128, 128), np.float32), 0) is None and s.rejected == 2
    assert s.step(frames[0], 0) is None  # the cache fills again from one


def test_a_model_file_for_other_inputs_is_refused_naming_both(tmp_path):
    path = save_model(tmp_path / "m.pt", _model(), {"ade_m": 1.0})
    model, metrics = load_model(path, expect=SMALL)
    assert metrics == {"ade_m": 1.0}
    x = torch.randn(1, 3, 4, 128, 128, generator=torch.Generator().manual_seed(3))
    with torch.inference_mode():
        torch.testing.assert_close(model(x), _model()(x))  # the same weights back
    for change, words in (({"history_steps": 5}, "T = 5"), ({"horizon_steps": 30}, "H = 30"),
                          ({"map_shape": (64, 64)}, "64 × 64"), ({"channels": ["elevation_m"]}, "['elevation_m']")):
        with pytest.raises(ModelFileError, match=r"trained for channels .* T = 3, H = 60, maps 128 × 128; .*" + words.replace("[", r"\[").replace("]", r"\]")):
            load_model(path, expect=SMALL.model_copy(update=change))
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"nope")
    with pytest.raises(ModelFileError, match="junk.pt: not a model file"):
        load_model(junk)
    with pytest.raises(ModelFileError, match="no such model file"):
        load_model(tmp_path / "missing.pt")


def test_onnx_export_runs_in_onnxruntime_equal_to_torch_within_1e_5(tmp_path, capsys):
    m = _model()
    path = save_model(tmp_path / "m.pt", m, {"val_ade_m": 0.5})
    assert main(["export-onnx", str(path), "--out", str(tmp_path / "onnx")]) == 0
    assert "max |difference|" in capsys.readouterr().out
    onnx = StreamingPredictor.from_onnx(tmp_path / "onnx", threads=2)
    assert onnx.backend.metrics == {"val_ade_m": 0.5} and onnx.config == m.config
    ref = StreamingPredictor(TorchBackend(m, threads=2))
    rng = np.random.default_rng(5)
    frames = rng.normal(size=(7, 4, 128, 128)).astype(np.float32)
    for k, f in enumerate(frames):
        a, b = onnx.step(f, k), ref.step(f, k)
        assert (a is None) == (b is None) == (k < 2)  # T = 3
        if a is not None:
            assert np.abs(a - b).max() <= 1e-5  # the bound, over 60 points of metres-scale output
    # the encoder takes a batch (the dimension is dynamic)
    batch = onnx.backend._encoder.run(None, {"maps": frames[:3]})[0]
    with torch.inference_mode():
        np.testing.assert_allclose(batch, m.encode(torch.from_numpy(frames[:3])).numpy(), atol=1e-5)
    # a directory without the files, and a broken file: named
    with pytest.raises(ModelFileError, match="no encoder.onnx"):
        StreamingPredictor.from_onnx(tmp_path / "nothing")
    (tmp_path / "onnx" / "encoder.onnx").write_bytes(b"not onnx")
    with pytest.raises(ModelFileError, match="not a loadable ONNX model"):
        StreamingPredictor.from_onnx(tmp_path / "onnx")


def test_dropout_acts_only_while_training():
    torch.manual_seed(0)
    m = CnnLstm(SMALL.model_copy(update={"dropout": 0.5}))
    x = torch.randn(2, 3, 4, 128, 128, generator=torch.Generator().manual_seed(4))
    m.train()
    with torch.no_grad():
        assert not torch.equal(m(x), m(x))  # half the encodings dropped, differently each call
    m.eval()
    with torch.inference_mode():
        torch.testing.assert_close(m(x), m(x), rtol=0, atol=0)  # at inference: none


def test_a_log_scaled_channel_enters_as_log_1_plus_x_over_scale():
    torch.manual_seed(0)
    m = CnnLstm(SMALL.model_copy(update={"log_scale": {"roughness_m2": 1e-4}})).eval()
    maps = torch.zeros(1, 4, 128, 128)
    maps[0, 1, 0, 0], maps[0, 1, 0, 1], maps[0, 0, 0, 0] = 1e-4, -5.0, 2.0
    t = m.encoder.transform(maps)
    # roughness (channel 1): log(1 + 1e-4 / 1e-4) = log 2; a negative variance counts as 0 -> log 1 = 0
    assert t[0, 1, 0, 0].item() == pytest.approx(np.log(2.0)) and t[0, 1, 0, 1].item() == 0.0
    assert t[0, 0, 0, 0].item() == 2.0  # elevation passes as it is
    # a model file from before log_scale (no such key) still loads, untransformed
    path_model = CnnLstm(SMALL)
    assert not bool(path_model.encoder.log_on.any())
    assert "log_on" not in path_model.state_dict()


def test_a_slope_channel_enters_as_its_rise_per_cell(tmp_path):
    torch.manual_seed(0)
    m = CnnLstm(SMALL.model_copy(update={"slope_channels": ["elevation_m"]})).eval()
    rows, cols = torch.meshgrid(torch.arange(128.0), torch.arange(128.0), indexing="ij")
    maps = torch.zeros(1, 4, 128, 128)
    maps[0, 0] = 0.3 * cols - 0.4 * rows + 5.0  # a plane: 0.3 up per column, 0.4 down per row
    maps[0, 2] = 7.0
    t = m.encoder.transform(maps)
    # |∇z| = √(0.3² + 0.4²) = 0.5 per cell everywhere, the edges' one-sided differences included; the
    # 5 m offset (the heights around the ego) is gone
    torch.testing.assert_close(t[0, 0], torch.full((128, 128), 0.5), rtol=0, atol=1e-5)
    assert torch.equal(t[0, 2], maps[0, 2])  # the other channels pass as they are
    # against numpy's gradient (the trainer's statistics use it) on a rough surface
    z = np.random.default_rng(3).normal(size=(128, 128)).astype(np.float32)
    maps[0, 0] = torch.from_numpy(z)
    np.testing.assert_allclose(m.encoder.transform(maps)[0, 0].numpy(), np.hypot(*np.gradient(z.astype(np.float64))),
                               rtol=1e-5, atol=1e-6)
    # the ONNX graph holds the transform: exported, its encoding of the plane is torch's
    assert export_onnx(m, tmp_path / "onnx") <= 1e-5  # the export's own check, on seeded inputs
    onnx = StreamingPredictor.from_onnx(tmp_path / "onnx", threads=1)
    assert onnx.config.slope_channels == ["elevation_m"]
    maps[0, 0] = 0.3 * cols - 0.4 * rows + 5.0
    with torch.inference_mode():
        np.testing.assert_allclose(onnx.backend._encoder.run(None, {"maps": maps.numpy()})[0],
                                   m.encode(maps).numpy(), atol=1e-5)


def test_a_forward_slope_channel_keeps_the_sign_of_the_rise_along_the_heading(tmp_path):
    torch.manual_seed(0)
    m = CnnLstm(SMALL.model_copy(update={"slope_channels": ["elevation_m"], "slope_form": "forward"})).eval()
    rows, cols = torch.meshgrid(torch.arange(128.0), torch.arange(128.0), indexing="ij")
    maps = torch.zeros(1, 4, 128, 128)
    maps[0, 0] = 0.3 * cols - 0.4 * rows + 5.0  # columns are the ego's x (its heading), rows its y
    t = m.encoder.transform(maps)
    # ∂z/∂x = +0.3 per cell: uphill ahead; the 0.4 across the heading and the 5 m offset are gone
    torch.testing.assert_close(t[0, 0], torch.full((128, 128), 0.3), rtol=0, atol=1e-5)
    maps[0, 0] = -maps[0, 0]  # the same plane driven the other way: downhill ahead, −0.3 (magnitude: 0.5 both)
    torch.testing.assert_close(m.encoder.transform(maps)[0, 0], torch.full((128, 128), -0.3), rtol=0, atol=1e-5)
    # against numpy's gradient along the columns (the trainer's statistics) on a rough surface
    z = np.random.default_rng(3).normal(size=(128, 128)).astype(np.float32)
    maps[0, 0] = torch.from_numpy(z)
    np.testing.assert_allclose(m.encoder.transform(maps)[0, 0].numpy(), np.gradient(z.astype(np.float64), axis=1),
                               rtol=1e-5, atol=1e-6)
    # the form travels with the model: through the ONNX export and its predictor.json
    assert export_onnx(m, tmp_path / "onnx") <= 1e-5
    assert StreamingPredictor.from_onnx(tmp_path / "onnx", threads=1).config.slope_form == "forward"
    with pytest.raises(ValueError, match="slope_form"):
        PredictorConfig(slope_channels=["elevation_m"], slope_form="sideways")


def test_slope_channels_must_be_fed_and_not_also_log_scaled():
    with pytest.raises(ValueError, match="slope channel 'elevation_m' is not fed to the encoder"):
        PredictorConfig(channels=["roughness_m2"], slope_channels=["elevation_m"])
    with pytest.raises(ValueError, match="'roughness_m2' cannot be fed both as a slope and log-scaled"):
        PredictorConfig(slope_channels=["roughness_m2"], log_scale={"roughness_m2": 1e-4})
