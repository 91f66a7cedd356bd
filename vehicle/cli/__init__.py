"""The `offroad` command line: one entry point, subcommands registered in vehicle.cli.commands."""
