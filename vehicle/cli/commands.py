"""The subcommand table: name -> (module, one-line help).

A module named here provides ``add_arguments(parser)`` and ``run(args) -> int``. It is imported only
when its command runs, so ``offroad --help`` stays fast and a heavy dependency (pybullet, torch)
loads only where it is used. Adding a command is one line here plus its module.
"""

COMMANDS: dict[str, tuple[str, str]] = {
    "sim": ("sim_bridge.cli_sim", "drive a scenario's route in the simulator and record MCAP"),
    "scenarios": ("sim_bridge.cli_scenarios", "list the built-in scenarios (or render one to PNG)"),
    "maps": ("perception.cli_maps", "replay a recorded scan into the five perception maps and render them to PNG"),
}
