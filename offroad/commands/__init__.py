"""The command table: name -> (group, module, one-line help).

A module named here provides ``add_arguments(parser)`` and ``run(args) -> int``. It is imported only when
its command runs, so ``offroad --help`` stays fast and a heavy dependency (pybullet, torch) loads only
where it is used: the onboard install (``pip install .``) runs ``offroad run`` and ``offroad log`` without
the extras. Adding a command is one line here plus its module.
"""

VEHICLE, SIMULATOR, DATA, EVALUATION = "vehicle", "simulator", "data and training", "evaluation"
GROUPS = (VEHICLE, SIMULATOR, DATA, EVALUATION)

COMMANDS: dict[str, tuple[str, str, str]] = {
    "run": (VEHICLE, "offroad.commands.run",
            "the onboard controller: CAN I/O, estimator, planner, safety gate, 100 Hz loop"),
    "can-setup": (VEHICLE, "offroad.commands.can_setup",
                  "bring the configured CAN link up at its bitrate (the unit's ExecStartPre, as root)"),
    "can-map": (VEHICLE, "offroad.commands.can_map",
                "check the vehicle's DBC and signal map against the controller and print what goes where"),
    "vcan-guest": (VEHICLE, "offroad.commands.vcan_guest",
                   "run a command in a user-mode Linux guest with SocketCAN and vcan0 up (a host without CAN)"),
    "ctl": (VEHICLE, "offroad.commands.ctl",
            "talk to a running `offroad run`: status, engage, disengage, reset (its control socket)"),
    "service-report": (VEHICLE, "offroad.commands.service_report",
                       "record why the service failed: systemd's result, the newest log's state (OnFailure=)"),
    "log": (VEHICLE, "offroad.commands.log",
            "inspect a runtime MCAP log (info) or export its CAN frames (candump, asc)"),
    "demo": (SIMULATOR, "offroad.commands.demo",
             "the closed loop: simulator + maps + planner + vehicle runtime over CAN, to the goal"),
    "sim": (SIMULATOR, "offroad.commands.sim", "drive a scenario's route in the simulator and record MCAP"),
    "vehicle-sim": (SIMULATOR, "offroad.commands.vehicle_sim",
                    "the simulated vehicle ECU on a CAN bus (HIL counterpart of `run`)"),
    "scenarios": (SIMULATOR, "offroad.commands.scenarios", "list the built-in scenarios (or render one to PNG)"),
    "collect": (DATA, "offroad.commands.collect",
                "record MANNED driving logs: the simulated human drives, the controller records"),
    "dataset": (DATA, "offroad.commands.dataset",
                "training samples from MANNED logs: T map stacks, 6 s future, cluster label"),
    "train": (DATA, "offroad.commands.train", "train the CNN-LSTM (or the history-only baseline) on a dataset"),
    "export-onnx": (DATA, "offroad.commands.export_onnx",
                    "export a trained CNN-LSTM to ONNX for onnxruntime (checked to 1e-5)"),
    "primitives": (DATA, "offroad.commands.primitives",
                   "build the behaviour-primitive library (CasADi: IPOPT + CVODES)"),
    "eval": (EVALUATION, "offroad.commands.eval",
             "the experiments as tables and figures, and docs/RESULTS.md (eval all)"),
    "results": (EVALUATION, "offroad.commands.results",
                "regenerate docs/RESULTS.md from a clean checkout: collect, build, evaluate (fixed seeds)"),
    "replay": (EVALUATION, "offroad.commands.replay",
               "the planner on a run's recorded maps and states (adaptive or fixed:SCENARIO weights)"),
    "maps": (EVALUATION, "offroad.commands.maps",
             "replay a recorded scan into the five perception maps and render them to PNG"),
}
