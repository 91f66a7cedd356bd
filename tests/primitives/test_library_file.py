"""The library file: round trip and every load error named."""

import numpy as np
import pytest

from planning.primitives.library import FORMAT_VERSION, LibraryError, PrimitiveLibrary, default_library_path


def test_default_paths_ship_in_the_package():
    for vehicle in ("tracked", "wheeled"):
        path = default_library_path(vehicle)
        assert path.parts[-4:] == ("planning", "primitives", "data", f"{vehicle}.npz") and path.is_file()
    with pytest.raises(ValueError, match="unknown vehicle 'hover'"):
        default_library_path("hover")


def test_round_trip(shipped, tmp_path):
    out = shipped.save(tmp_path / "lib")  # suffix added
    assert out.name == "lib.npz"
    back = PrimitiveLibrary.load(out, vehicle=shipped.vehicle)
    assert back.config == shipped.config and back.behaviour_names == shipped.behaviour_names
    for name in ("states", "controls", "start_bin", "end_bin", "behaviour", "feasible", "t_s"):
        np.testing.assert_array_equal(getattr(back, name), getattr(shipped, name))
    assert not back.states.flags.writeable


def test_missing_file(tmp_path):
    with pytest.raises(LibraryError, match=r"nope\.npz: no such file"):
        PrimitiveLibrary.load(tmp_path / "nope.npz")


def test_not_an_npz(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"this is not a zip archive")
    with pytest.raises(LibraryError, match=r"bad\.npz: not a readable \.npz"):
        PrimitiveLibrary.load(bad)


def _rewrite(src, dst, **changes):
    with np.load(src, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    data.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        del data[key]
    np.savez_compressed(dst, **data)
    return dst


def test_wrong_format_version(tmp_path):
    bad = _rewrite(default_library_path("tracked"), tmp_path / "old.npz", format_version=np.array(FORMAT_VERSION + 98))
    with pytest.raises(LibraryError, match=rf"old\.npz: format version {FORMAT_VERSION + 98}, this code reads {FORMAT_VERSION}"):
        PrimitiveLibrary.load(bad)


def test_wrong_vehicle():
    with pytest.raises(LibraryError, match=r"tracked\.npz: built for vehicle 'tracked', not 'wheeled'"):
        PrimitiveLibrary.load(default_library_path("tracked"), vehicle="wheeled")


def test_missing_array_and_inconsistent_shapes(tmp_path):
    src = default_library_path("wheeled")
    with pytest.raises(LibraryError, match=r"cut\.npz: missing arrays controls"):
        PrimitiveLibrary.load(_rewrite(src, tmp_path / "cut.npz", controls=None))
    with np.load(src) as z:
        short = z["states"][:, :-1]
    with pytest.raises(LibraryError, match=r"short\.npz: .*states shape"):
        PrimitiveLibrary.load(_rewrite(src, tmp_path / "short.npz", states=short))
    with np.load(src) as z:
        states, feasible = z["states"].copy(), z["feasible"]
    states[np.flatnonzero(feasible)[0], 5, 0] = np.nan
    with pytest.raises(LibraryError, match=r"nan\.npz: .*feasible primitive holds non-finite"):
        PrimitiveLibrary.load(_rewrite(src, tmp_path / "nan.npz", states=states))
