"""The versions of the numerical libraries a results page was measured with.

The drives and the collections are chaotic in the last bits of their arithmetic: the same code and seeds
on another release of numpy, scipy, pybullet or CasADi drive another path (measured in session 23: the
fixed-row `cross` drive of docs/RESULTS.md took 26.42 s to its goal on the machine that made the page and
27.93 s on a fresh install of the same commit; the collection's `cross` run 150 s against 81 s). So the page
says what it ran on, and `constraints.txt` pins that set for a reader who wants the numbers to the digit.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

NUMERICAL_LIBRARIES = ("numpy", "scipy", "pybullet", "casadi", "torch", "onnxruntime", "filterpy", "ruckig")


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
