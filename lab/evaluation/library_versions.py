"""The versions of the numerical libraries a results page was measured with.

The drives and the collections are chaotic in the last bits of their arithmetic: the same code and seeds
on another release of numpy, scipy, pybullet or CasADi drive another path (docs/journal.md has a drive
whose time to goal moved by 1.5 s between two installs of one commit). So the page
says what it ran on, and `constraints.txt` pins that set for a reader who wants the numbers to the digit.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

NUMERICAL_LIBRARIES = ("numpy", "scipy", "pybullet", "embreex", "casadi", "torch", "onnxruntime", "filterpy", "ruckig")


def library_versions(names: tuple[str, ...] = NUMERICAL_LIBRARIES) -> dict[str, str]:
    """{distribution: installed version} ("not installed" where it is not)."""
    out = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def library_versions_line() -> str:
    return ", ".join(f"{name} {v}" for name, v in library_versions().items())
