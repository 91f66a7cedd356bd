"""Offline tools, never on the vehicle: datasets from MANNED logs, training and ONNX export, the primitive
library build, log replay, the experiments, map rendering and the closed-loop harness that drives the
simulator with the onboard controller. Needs the extras (`pip install -e .[sim,train,lab]`)."""
