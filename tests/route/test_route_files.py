"""Route files: GPX (route / track / waypoints) and CSV load and round-trip; every refusal names file and line."""

from pathlib import Path

import numpy as np
import pytest

from foundation.geo.local_utm import LocalUtmFrame
from planning.route import GlobalRoute, RouteFileError, load_route, write_gpx

# Three points ~111 m apart going north, then east, near Jacksboro (the simulator's DEM origin area).
LAT = [33.2000, 33.2010, 33.2010]
LON = [-98.1500, -98.1500, -98.1488]
M_PER_DEG_LAT = 110_900.0  # at 33° N, to ±0.1 %
M_PER_DEG_LON = 93_320.0  # 111 320 · cos 33.2° (spherical estimate, to ±0.3 %)


def _gpx(body: str) -> str:
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1">\n{body}\n</gpx>\n')


def _pts(tag: str, lat=LAT, lon=LON) -> str:
    return "\n".join(f'<{tag} lat="{a}" lon="{o}"/>' for a, o in zip(lat, lon))


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _check_geometry(route: GlobalRoute):
    np.testing.assert_array_equal(route.latitude_deg, LAT)
    np.testing.assert_array_equal(route.longitude_deg, LON)
    np.testing.assert_allclose(route.xy_m[0], [0.0, 0.0], atol=1e-6)  # the default frame sits on point 0
    # 0.001° north ≈ 110.9 m; then 0.0012° east ≈ 0.0012 · 93 320 = 112.0 m (UTM grid, not exactly east: ±1 m)
    assert route.xy_m[1, 1] == pytest.approx(0.001 * M_PER_DEG_LAT, rel=2e-3)
    assert route.xy_m[2, 0] - route.xy_m[1, 0] == pytest.approx(0.0012 * M_PER_DEG_LON, rel=5e-3)
    assert route.length_m == pytest.approx(0.001 * M_PER_DEG_LAT + 0.0012 * M_PER_DEG_LON, rel=5e-3)
    assert route.frame.zone == 14  # −98.15° lies in UTM zone 14 (−102° … −96°)


def test_gpx_route_track_and_waypoints(tmp_path):
    for name, body, want_name in [
        ("rte.gpx", f"<rte><name>patrol</name>{_pts('rtept')}</rte>", "patrol"),
        ("trk.gpx", f"<trk><name>drive</name><trkseg>{_pts('trkpt', LAT[:2], LON[:2])}</trkseg>"
                    f"<trkseg>{_pts('trkpt', LAT[2:], LON[2:])}</trkseg></trk>", "drive"),  # segments joined
        ("wpt.gpx", _pts("wpt"), "wpt"),  # no name anywhere: the file's stem
    ]:
        route = load_route(_write(tmp_path, name, _gpx(body)))
        assert route.name == want_name
        _check_geometry(route)


def test_gpx_prefers_the_route_over_tracks_and_waypoints(tmp_path):
    body = (f"<wpt lat='0' lon='0'/><rte><name>r</name>{_pts('rtept')}</rte>"
            f"<trk><trkseg><trkpt lat='10' lon='10'/><trkpt lat='10.001' lon='10'/></trkseg></trk>")
    route = load_route(_write(tmp_path, "all.gpx", _gpx(body)))
    assert route.name == "r"
    _check_geometry(route)


def test_csv_with_other_columns_comments_and_a_bom(tmp_path):
    text = "\ufeff# exported by hand\nName, Latitude ,Longitude,ele\n" + "".join(
        f"p{i},{a},{o},300\n" for i, (a, o) in enumerate(zip(LAT, LON))) + "\n"
    route = load_route(_write(tmp_path, "route.csv", text))
    assert route.name == "route"
    _check_geometry(route)


def test_write_gpx_then_load_gives_the_same_route(tmp_path):
    frame = LocalUtmFrame(33.2, -98.15)
    xy = np.array([[0.0, 0.0], [50.0, 10.0], [120.5, -30.25], [200.0, 0.0]])
    route = GlobalRoute.from_local_xy(xy, frame, name="ramp")
    path = write_gpx(route, tmp_path / "ramp.gpx")
    back = load_route(path, frame=frame)
    assert back.name == "ramp"
    np.testing.assert_array_equal(back.latitude_deg, route.latitude_deg)  # full float precision in the file
    np.testing.assert_allclose(back.xy_m, xy, atol=1e-6)  # local metres survive WGS84 and back to a µm
    assert [p.name for p in tmp_path.iterdir()] == ["ramp.gpx"]  # no temporary file left behind


def test_csv_round_trip_through_gpx(tmp_path):
    csv_route = load_route(_write(tmp_path, "a.csv", "lat,lon\n" + "".join(f"{a},{o}\n" for a, o in zip(LAT, LON))))
    back = load_route(write_gpx(csv_route, tmp_path / "a.gpx"), frame=csv_route.frame)
    np.testing.assert_array_equal(back.xy_m, csv_route.xy_m)


def test_consecutive_duplicates_are_removed_and_counted(tmp_path):
    text = "lat,lon\n" + "".join(f"{a},{o}\n" for a, o in zip([LAT[0], *LAT, LAT[2]], [LON[0], *LON, LON[2]]))
    route = load_route(_write(tmp_path, "dup.csv", text))
    assert route.duplicates_removed == 2 and len(route.xy_m) == 3  # 5 rows, 2 repeats
    _check_geometry(route)


def test_a_given_frame_is_used(tmp_path):
    frame = LocalUtmFrame(33.1990, -98.1500)  # 0.001° (≈ 110.9 m) south of the first point
    route = load_route(_write(tmp_path, "r.csv", "lat,lon\n" + "".join(f"{a},{o}\n" for a, o in zip(LAT, LON))), frame)
    assert route.frame is frame
    assert route.xy_m[0, 1] == pytest.approx(0.001 * M_PER_DEG_LAT, rel=2e-3)


CSV_REFUSALS = [
    ("lat,lon\n33.2,-98.15\n33.2,-98.15\n", None, "at least 2 distinct points, got 1"),
    ("lat,lon\n", None, "a header but no points"),
    ("", None, "empty: no header row"),
    ("name,x,y\na,1,2\n", 1, "has no latitude column"),
    ("lat,latitude,lon\n1,1,1\n", 1, "2 latitude columns"),
    ("lat,lon\n33.2,-98.15\n33.2x,-98.15\n", 3, "latitude '33.2x' is not a number"),
    ("lat,lon\n33.2,-98.15\n33.2,\n", 3, "longitude '' is not a number"),
    ("lat,lon\n33.2,-98.15\n33.2\n", 3, "1 fields"),
    ("lat,lon\n33.2,-98.15\nnan,-98.15\n", 3, "non-finite coordinate"),
    ("lat,lon\n33.2,-98.15\n33.2,inf\n", 3, "non-finite coordinate"),
    ("lat,lon\n91.0,-98.15\n33.2,-98.15\n", 2, r"latitude 91.0 is outside \[-90, 90\]"),
    ("lat,lon\n33.2,-98.15\n33.2,-180.5\n", 3, r"longitude -180.5 is outside \[-180, 180\]"),
    # 0.02° of latitude ≈ 2.2 km > 1 km: the typo check, at the far end of the segment
    ("lat,lon\n33.2,-98.15\n33.201,-98.15\n33.221,-98.15\n", 4, r"2218\.\d m from the point before it"),
    ("# c\n\nlat,lon\n33.2,-98.15\n33.2,-98.15\n\n33.2,-98.1\n", 7, r"\d+\.\d m from the point before"),
    ("lat,lon\n85.0,0.0\n85.001,0.0\n", 2, "cannot make a local frame here"),  # UTM stops at 84° N
    ("lat,lon\n33.2,-98.15\n33.2,\"-98.15\"x\n", 3, "malformed CSV"),  # text after a closing quote
]


@pytest.mark.parametrize("text, line, message", CSV_REFUSALS)
def test_csv_refusals_name_the_file_and_line(tmp_path, text, line, message):
    path = _write(tmp_path, "bad.csv", text)
    with pytest.raises(RouteFileError, match=message) as e:
        load_route(path)
    assert e.value.path == str(path) and e.value.line == line
    assert str(e.value).startswith(f"{path}, line {line}: " if line else f"{path}: ")


GPX_REFUSALS = [
    ("<gpx><rte>", "not a readable GPX file"),
    ("not xml at all", "not a readable GPX file"),
    (_gpx(""), "holds no points"),
    (_gpx("<rte><rtept lat='abc' lon='1'/></rte>"), "not a readable GPX file"),
    (_gpx("<rte><rtept lon='1'/></rte>"), "not a readable GPX file"),  # gpxpy: latitude is mandatory
    (_gpx("<rte><name>a</name><rtept lat='1' lon='1'/></rte><rte><name>b</name><rtept lat='1' lon='1'/></rte>"),
     "2 routes with points .'a', 'b'."),
    (_gpx("<trk><trkseg><trkpt lat='1' lon='1'/></trkseg></trk><trk><trkseg><trkpt lat='2' lon='2'/></trkseg></trk>"),
     "2 tracks with points"),
    (_gpx(_pts("rtept", [33.2, 33.2], [-98.15, -98.15]).join(["<rte>", "</rte>"])), "at least 2 distinct points"),
    (_gpx(_pts("rtept", [33.2, 33.2, float("nan")], LON).join(["<rte>", "</rte>"])), "route point 3: non-finite"),
    (_gpx(_pts("trkpt", [33.2, 95.0], LON[:2]).join(["<trk><trkseg>", "</trkseg></trk>"])),
     "track point 2: latitude 95.0 is outside"),
    # 1.15° of longitude at 33.2° N ≈ 1.15 · 93 320 m ≈ 107 300 m (spherical estimate; the ellipsoid says 107 2xx)
    (_gpx(_pts("wpt", [33.2, 33.2], [-98.15, -97.0])), r"waypoint 2: 107\d{3}\.\d m from the point before"),
]


@pytest.mark.parametrize("text, message", GPX_REFUSALS)
def test_gpx_refusals_name_the_file_and_point(tmp_path, text, message):
    path = _write(tmp_path, "bad.gpx", text)
    with pytest.raises(RouteFileError, match=message) as e:
        load_route(path)
    assert str(e.value).startswith(f"{path}: ") and e.value.line is None


def test_file_level_refusals(tmp_path):
    with pytest.raises(RouteFileError, match="missing.gpx: no such file"):
        load_route(tmp_path / "missing.gpx")
    with pytest.raises(RouteFileError, match=r"unknown route file type '.kml'; expected one of .gpx, .csv"):
        load_route(_write(tmp_path, "r.kml", "x"))
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(RouteFileError, match="dir.csv: not a regular file"):
        load_route(tmp_path / "dir.csv")
    (tmp_path / "latin1.csv").write_bytes("lat,lon\n33.2,-98.15 # caf\xe9\n".encode("latin-1"))
    with pytest.raises(RouteFileError, match="not UTF-8 text"):
        load_route(tmp_path / "latin1.csv")


def test_max_segment_and_origin_distance_are_configurable(tmp_path):
    path = _write(tmp_path, "r.csv", "lat,lon\n33.2,-98.15\n33.21,-98.15\n")  # 0.01° ≈ 1109 m
    with pytest.raises(RouteFileError, match="line 3: 1109"):
        load_route(path)
    assert load_route(path, max_segment_m=1200.0).length_m == pytest.approx(0.01 * M_PER_DEG_LAT, rel=2e-3)
    far_frame = LocalUtmFrame(34.2, -98.15)  # 1° ≈ 111 km north of the route
    with pytest.raises(RouteFileError, match=r"line 2: 110\.\d km from the local frame's origin"):
        load_route(path, frame=far_frame, max_segment_m=1200.0)


def test_a_simulator_scenario_route_exports_and_loads_back(tmp_path):
    from sim_bridge.terrain.registry import make_scenario

    s = make_scenario("ramp", seed=1, extent_m=120.0)
    frame = LocalUtmFrame(s.origin_lat_deg, s.origin_lon_deg)
    route = GlobalRoute.from_local_xy(s.route_xy_m, frame, name=s.name)
    back = load_route(write_gpx(route, tmp_path / "ramp.gpx"), frame=frame)
    assert back.name == "ramp" and len(back.xy_m) == len(s.route_xy_m)
    np.testing.assert_allclose(back.xy_m, s.route_xy_m, atol=1e-6)  # the scenario's own polyline, to a µm
    assert back.length_m == pytest.approx(s.route_length_m, abs=1e-5)
