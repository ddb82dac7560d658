"""The viewers' doors: a Tacview ACMI file parsed back against the run's record, and JSBSim's own
FlightGear stream received on a loopback UDP port and decoded (its net FDM packet)."""

import csv
import json
import socket
import struct

import numpy as np
import pytest

from jsbadapt.aircraft import load_aircraft

FT_M = 0.3048


def read_acmi(path):
    """An ACMI 2.x text file, read independently of the writer: the global properties, and each
    frame's time and object 1's properties (T split into its six numbers)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[:2] == ["FileType=text/acmi/tacview", "FileVersion=2.2"]
    header, frames, t = {}, [], None
    for line in lines[2:]:
        if line.startswith("#"):
            t = float(line[1:])
            continue
        obj, _, rest = line.partition(",")
        props = dict(item.split("=", 1) for item in rest.split(","))
        if obj == "0":
            header.update(props)
        else:
            assert obj == "1" and t is not None
            props["T"] = [float(v) for v in props["T"].split("|")]
            frames.append((t, props))
    return header, frames


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


@pytest.fixture(scope="module")
def jsbsim_run(tmp_path_factory):
    from jsbadapt.cli import main
    root = tmp_path_factory.mktemp("acmi")
    assert main(["fly", "--maneuver", "f16-fig1", "--duration", "3", "--no-plots", "--record-hz", "50",
                 "--acmi", str(root / "run.acmi"), "--out", str(root / "run")]) == 0
    return root


def test_the_jsbsim_record_gains_position_mach_and_load_factor(jsbsim_run):
    ts = read_csv(jsbsim_run / "run" / "timeseries.csv")
    fc = load_aircraft("f16").flight_condition("FC1")
    assert ts["h_ft"][0] == pytest.approx(fc.altitude_ft, abs=1.0)
    assert ts["mach"][0] == pytest.approx(fc.mach, rel=1e-4)
    assert ts["nz_g"][0] == pytest.approx(1.0, abs=0.01)           # trimmed in level flight
    assert ts["nz_g"].max() > 1.5                                   # the pull to 10 deg alpha
    # heading north at about V: the latitude grows by the distance flown over the Earth's radius
    north_ft = np.radians(ts["lat_deg"][-1] - ts["lat_deg"][0]) * 20.9e6
    assert north_ft == pytest.approx(ts["V_fps"].mean() * ts["t"][-1], rel=0.05)


def test_an_acmi_file_parsed_back_matches_the_runs_record(jsbsim_run):
    header, frames = read_acmi(jsbsim_run / "run.acmi")
    ts = read_csv(jsbsim_run / "run" / "timeseries.csv")
    summary = json.loads((jsbsim_run / "run" / "summary.json").read_text())
    assert header["Title"] == "f16-fig1 on jsbsim f16 at FC1"
    assert [t for t, _ in frames] == pytest.approx(list(ts["t"]), abs=5e-4)     # one frame a record row
    T = np.array([p["T"] for _, p in frames])
    np.testing.assert_allclose(T[:, 0], ts["lon_deg"], atol=1e-8)
    np.testing.assert_allclose(T[:, 1], ts["lat_deg"], atol=1e-8)
    np.testing.assert_allclose(T[:, 2], ts["h_ft"] * FT_M, atol=1e-3)
    roll = (ts["phi_deg"] + 180.0) % 360.0 - 180.0
    assert np.ptp(ts["phi_deg"]) > 180       # the record's roll is unwrapped, the file's within +-180
    np.testing.assert_allclose((T[:, 3] - roll + 180.0) % 360.0 - 180.0, 0.0, atol=1e-4)
    np.testing.assert_allclose(T[:, 4], ts["theta_deg"], atol=1e-4)
    np.testing.assert_allclose(T[:, 5], ts["psi_deg"] % 360.0, atol=1e-4)
    limits = summary["surface_limit_deg"]
    for prop, column, j, sign in (("AileronLeft", "da_pos_deg", 0, 1), ("AileronRight", "da_pos_deg", 0, -1),
                                  ("Rudder", "dr_pos_deg", 1, 1), ("Elevator", "de_pos_deg", 2, 1)):
        lower, upper = limits[j]
        over = np.where(ts[column] >= 0, ts[column] / upper, -ts[column] / lower)
        np.testing.assert_allclose([float(p[prop]) for _, p in frames], sign * over, atol=1e-5)
    for prop, column, scale in (("AOA", "alpha_deg", 1.0), ("TAS", "V_fps", FT_M), ("Mach", "mach", 1.0),
                                ("VerticalGForce", "nz_g", 1.0)):
        np.testing.assert_allclose([float(p[prop]) for _, p in frames], ts[column] * scale, atol=1e-5)


def test_dead_reckoning_follows_jsbsims_own_track(jsbsim_run):
    """The surrogate's track is dead-reckoned from speed, attitude and flow angles: from JSBSim's
    record the same integration lands within metres of JSBSim's position (still air)."""
    from jsbadapt.acmi import dead_reckoned
    ts = read_csv(jsbsim_run / "run" / "timeseries.csv")
    x = np.radians(np.column_stack([ts[c] for c in ("p_deg_s", "q_deg_s", "r_deg_s", "alpha_deg", "beta_deg",
                                                     "phi_deg", "theta_deg")]))
    track = dead_reckoned(ts["t"], x, ts["V_fps"], ts["h_ft"][0])
    north_ft = np.radians(track["lat_deg"] - ts["lat_deg"]) * 20.9e6
    east_ft = np.radians(track["lon_deg"] - ts["lon_deg"]) * 20.9e6
    assert np.max(np.hypot(north_ft, east_ft)) < 10.0        # of about 2,700 ft flown
    assert np.max(np.abs(track["h_ft"] - ts["h_ft"])) < 5.0
    np.testing.assert_allclose((track["psi_deg"] - ts["psi_deg"] + 180.0) % 360.0 - 180.0, 0.0, atol=0.1)


def test_a_surrogate_run_writes_its_acmi_file_too(cli, tmp_path):
    rc, out, err = cli("fly", "--plant", "surrogate", "--maneuver", "paper-fig1", "--duration", "1", "--no-plots",
                       "--acmi", tmp_path / "s.acmi", "--out", tmp_path / "run")
    assert rc == 0, err
    _, frames = read_acmi(tmp_path / "s.acmi")
    ts = read_csv(tmp_path / "run" / "timeseries.csv")
    assert len(frames) == len(ts["t"])
    T = np.array([p["T"] for _, p in frames])
    assert T[0, 2] == pytest.approx(load_aircraft("f16").flight_condition("FC1").altitude_ft * FT_M)
    np.testing.assert_allclose(T[:, 4], ts["theta_deg"], atol=1e-4)
    assert T[-1, 1] > T[0, 1] and "Mach" not in frames[0][1]     # heading north; no Mach without JSBSim


def test_compare_records_each_plant_in_its_run_folder(cli, tmp_path):
    rc, _, err = cli("compare", "--duration", "0.5", "--no-plots", "--acmi", "--out", tmp_path / "c")
    assert rc == 0, err
    for plant in ("jsbsim", "surrogate"):
        header, frames = read_acmi(tmp_path / "c" / plant / "flight.acmi")
        ts = read_csv(tmp_path / "c" / plant / "timeseries.csv")
        assert f"on {plant} " in header["Title"] and len(frames) == len(ts["t"])
        np.testing.assert_allclose([float(p["AOA"]) for _, p in frames], ts["alpha_deg"], atol=1e-4)
    assert "Mach" in read_acmi(tmp_path / "c" / "jsbsim" / "flight.acmi")[1][0][1]


def test_compare_s_two_tracks_start_together_at_sea_level(cli, tmp_path):
    """paper-fig3 at FC2: JSBSim flies its sea-level air raised to its 2000 ft above the ground, and
    the surrogate's dead-reckoned track starts there too."""
    rc, _, err = cli("compare", "--maneuver", "paper-fig3", "--duration", "0.2", "--no-plots", "--acmi",
                     "--out", tmp_path / "c")
    assert rc == 0, err
    start = [read_acmi(tmp_path / "c" / plant / "flight.acmi")[1][0][1]["T"][2] for plant in ("jsbsim", "surrogate")]
    assert start[0] == pytest.approx(2000.0 * FT_M, abs=0.01) and start[1] == pytest.approx(start[0], abs=0.01)


def test_a_campaign_records_each_jsbsim_case_beside_its_summary(tmp_path):
    import jsbadapt
    campaign = tmp_path / "c.toml"
    campaign.write_text('name = "rec"\n[run]\nduration_s = 0.5\nacmi = true\nrecord_hz = 50.0\n'
                        '[[grid]]\nplant = ["jsbsim", "surrogate"]\nmaneuver = ["f16-fig1"]\n')
    assert jsbadapt.batch(campaign, tmp_path / "out", workers=1).passed
    cases = {("-jsbsim-" in d.name): d for d in (tmp_path / "out" / "cases").iterdir()}
    assert len(cases) == 2 and not (cases[False] / "flight.acmi").exists()      # the surrogate case: none
    case = cases[True]
    header, frames = read_acmi(case / "flight.acmi")
    assert len(frames) == 26 and frames[-1][0] == pytest.approx(0.5)         # 0.5 s at 50 Hz, both ends
    assert header["Title"].startswith("f16-fig1 on jsbsim")


def test_an_acmi_path_that_cannot_be_written_is_bad_input(cli, tmp_path):
    rc, _, err = cli("fly", "--plant", "surrogate", "--duration", "0.1", "--acmi", tmp_path / "no" / "x.acmi",
                     "--out", tmp_path / "run")
    assert rc == 2 and err.count("\n") == 1 and "no folder" in err and not (tmp_path / "run").exists()


# JSBSim's net FDM packet, protocol 24 (src/input_output/net_fdm.hxx), network byte order: version,
# padding, longitude, latitude, altitude (rad, rad, m, doubles), agl, phi, theta, psi, alpha, beta (floats)
NET_FDM_HEAD = struct.Struct(">IIdddffffff")


def test_the_flightgear_stream_is_jsbsims_net_fdm_packet(cli, tmp_path):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    sock.bind(("127.0.0.1", 0))
    try:
        rc, _, err = cli("fly", "--maneuver", "f16-fig1", "--duration", "2", "--no-plots", "--record-hz", "1000",
                         "--flightgear", f"127.0.0.1:{sock.getsockname()[1]}", "--out", tmp_path / "run")
        assert rc == 0, err
        sock.settimeout(0.5)
        packets = []
        try:
            while True:
                packets.append(sock.recv(4096))
        except socket.timeout:
            pass
    finally:
        sock.close()
    ts = read_csv(tmp_path / "run" / "timeseries.csv")
    heads = [NET_FDM_HEAD.unpack_from(p) for p in packets]
    assert {len(p) for p in packets} == {408} and {h[0] for h in heads} == {24}
    # each packet of the flight is a state of the record: the same latitude, and attitude as floats
    lat = np.radians(ts["lat_deg"])
    matched = []
    for version, _, lon, la, alt, agl, phi, theta, psi, alpha, beta in heads:
        k = int(np.argmin(np.abs(lat - la)))
        if abs(lat[k] - la) > 1e-12 or k == 0:
            continue                   # the trim's packets, before the record starts
        matched.append(k)
        assert lon == pytest.approx(np.radians(ts["lon_deg"][k]), abs=1e-12)
        assert alt == pytest.approx(ts["h_ft"][k] * FT_M, abs=1e-4)     # the CSV keeps 10 digits
        assert np.remainder(phi - np.radians(ts["phi_deg"][k]) + np.pi, 2 * np.pi) - np.pi == pytest.approx(0, abs=1e-6)
        assert theta == pytest.approx(np.radians(ts["theta_deg"][k]), abs=1e-6)
        assert psi == pytest.approx(np.radians(ts["psi_deg"][k] % 360.0), abs=1e-5)
        assert alpha == pytest.approx(np.radians(ts["alpha_deg"][k]), abs=1e-6)
    steps = np.diff(matched)
    assert len(matched) >= 0.95 * 2 * 60 and set(steps) <= {16, 17}, steps     # JSBSim's 60 Hz at 1 kHz


def test_realtime_paces_the_flight_to_the_wall_clock(cli, tmp_path):
    rc, _, err = cli("fly", "--duration", "0.5", "--no-plots", "--realtime", "--out", tmp_path / "run")
    assert rc == 0, err
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["loop_wall_s"] >= 0.5


def test_flightgear_and_realtime_are_jsbsims(cli, tmp_path):
    rc, _, err = cli("fly", "--plant", "surrogate", "--duration", "0.1", "--flightgear", "5550", "--out", tmp_path)
    assert rc == 2 and err.count("\n") == 1 and "JSBSim's" in err
    rc, _, err = cli("fly", "--flightgear", "localhost:99999", "--out", tmp_path)
    assert rc == 2 and err.count("\n") == 1 and "1 to 65535" in err
