"""Training the CNN-LSTM of paper §3.2 (torch) and exporting it to ONNX for the onboard predictor."""
