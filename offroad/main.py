"""Entry point of `offroad`: one dispatcher over the command table (offroad/commands/__init__.py).

``offroad --help`` lists the commands by group. A command's module is imported only when it runs; one
that needs a library of an extra the install lacks (the onboard install has none) stops with the extra
to install, not a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from foundation.config import ConfigError
from offroad.commands import COMMANDS, GROUPS

# The library -> the extra that brings it (pyproject.toml [project.optional-dependencies]).
EXTRA_OF = {"pybullet": "sim", "tqdm": "sim", "matplotlib": "sim", "torch": "train", "onnx": "train",
            "casadi": "lab"}


def _grouped_commands() -> str:
    width = max(len(name) for name in COMMANDS) + 2
    lines = []
    for group in GROUPS:
        lines.append(f"{group}:")
        lines += [f"  {name:<{width}}{text}" for name, (g, _, text) in COMMANDS.items() if g == group]
        lines.append("")
    return "\n".join(lines) + "offroad COMMAND --help: that command's options."


def build_parser(selected: str | None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="offroad",
        description="offroad-pilot: human-like off-road motion planner and CAN vehicle controller.",
        epilog=_grouped_commands(), formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", help="one of the commands below")
    sub.required = True
    for name, (_, module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, description=help_text)
        if name == selected:
            module = importlib.import_module(module_name)
            module.add_arguments(p)
            p.set_defaults(_run=module.run)
    return parser


def _missing_extra(exc: ModuleNotFoundError) -> str | None:
    top = (exc.name or "").split(".")[0]
    extra = EXTRA_OF.get(top)
    return None if extra is None else (f"this command needs {top}, which the install lacks: "
                                       f"pip install 'offroad-pilot[{extra}]' (from a checkout: pip install -e '.[{extra}]')")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    selected = next((a for a in argv if not a.startswith("-")), None)
    command = selected if selected in COMMANDS else None
    try:
        args = build_parser(command).parse_args(argv)
        return int(args._run(args) or 0)
    except ModuleNotFoundError as exc:
        message = _missing_extra(exc)
        if message is None:
            raise
        print(f"offroad {command}: error: {message}", file=sys.stderr)
        return 2
    except (ConfigError, ValueError, OSError) as exc:  # a file, a port, a device: named by the message
        print(f"offroad {command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"offroad {command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
