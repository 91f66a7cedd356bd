"""library_versions: what a results page was measured with, by distribution name."""

from importlib.metadata import version

from lab.evaluation.library_versions import NUMERICAL_LIBRARIES, library_versions, library_versions_line


def test_each_numerical_library_is_named_with_its_installed_version():
    found = library_versions()
    assert tuple(found) == NUMERICAL_LIBRARIES  # in that order
    assert found["numpy"] == version("numpy") and found["casadi"] == version("casadi")
    assert library_versions_line().startswith(f"numpy {version('numpy')}, scipy {version('scipy')}, ")


def test_a_library_that_is_not_installed_says_so():
    assert library_versions(("numpy", "no-such-distribution-xyz")) == {
        "numpy": version("numpy"), "no-such-distribution-xyz": "not installed"}
