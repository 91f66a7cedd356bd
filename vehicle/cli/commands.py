"""The subcommand table: name -> (module, one-line help).

A module named here provides ``add_arguments(parser)`` and ``run(args) -> int``. It is imported only
when its command runs, so ``offroad --help`` stays fast and a heavy dependency (pybullet, torch)
loads only where it is used. Adding a command is one line here plus its module.
"""

COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("sim_bridge.cli_demo", "the closed loop: simulator + maps + planner + vehicle runtime over CAN, to the goal"),
    "collect": ("sim_bridge.cli_collect", "record MANNED driving logs: the simulated human drives, the controller records"),
    "sim": ("sim_bridge.cli_sim", "drive a scenario's route in the simulator and record MCAP"),
    "scenarios": ("sim_bridge.cli_scenarios", "list the built-in scenarios (or render one to PNG)"),
    "run": ("vehicle.cli_run", "the onboard controller: CAN I/O, estimator, planner, safety gate, 100 Hz loop"),
    "vehicle-sim": ("sim_bridge.cli_vehicle_sim", "the simulated vehicle ECU on a CAN bus (HIL counterpart of `run`)"),
    "log": ("vehicle.logging.cli_log", "inspect a runtime MCAP log (info) or export its CAN frames (candump, asc)"),
    "primitives": ("planning.primitives.cli_primitives", "build the behaviour-primitive library (CasADi: IPOPT + CVODES)"),
    "dataset": ("planning.dataset.cli_dataset", "training samples from MANNED logs: T map stacks, 6 s future, cluster label"),
    "train": ("planning.prediction.cli_train", "train the CNN-LSTM (or the history-only baseline) on a dataset"),
    "export-onnx": ("planning.prediction.cli_export_onnx", "export a trained CNN-LSTM to ONNX for onnxruntime (checked to 1e-5)"),
    "replay": ("planning.replay.cli_replay", "the planner on a run's recorded maps and states (adaptive or fixed:SCENARIO weights)"),
    "eval": ("planning.evaluation.cli_eval", "the experiments as tables and figures (prediction: the paper's ADE/FDE table)"),
    "maps": ("perception.cli_maps", "replay a recorded scan into the five perception maps and render them to PNG"),
}
