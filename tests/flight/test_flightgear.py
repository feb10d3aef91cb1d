"""``bellerophon nominal --flightgear HOST:PORT``: the history replayed as FlightGear native-FDM v24
UDP packets, one per row, decoded here with flightgear-python's struct; paced at t_k / speed
from the start; a bad endpoint or speed is one line, exit 2, before any flight."""
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from flightgear_python.fdm_v24 import fdm_struct

from bellerophon.cli import main
from bellerophon.errors import InputError
from bellerophon.flight import flightgear, simulate
from bellerophon.flight.simulate import run_nominal
from synthetic import synthetic_flight

SHORT = "simulation.max_flight_time_s=20"
RCAM = str(Path(__file__).resolve().parents[2] / "trajectories" / "rcam")
FT = 0.3048


class Receiver:
    """A UDP socket on 127.0.0.1 (port 0: any free one), read by a thread until :meth:`close`
    (UDP may drop what a full receive buffer cannot hold: the replays here are paced at 100x)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)   # room for a whole replay
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.received = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        while not self._stop.is_set():
            try:
                self.received.append(self.sock.recv(4096))
            except socket.timeout:
                pass

    def close(self):
        """Stop after the datagrams in flight have arrived; returns them."""
        time.sleep(0.2)
        self._stop.set()
        self._thread.join()
        self.sock.close()
        return self.received


@pytest.fixture(scope="module")
def short_history():
    """The first 20 s of the B1 flight (201 rows at 10 Hz)."""
    return run_nominal(overrides=[SHORT])[1].history


def test_every_row_arrives_as_a_packet_with_the_history_state(short_history):
    h = short_history
    rx = Receiver()
    started = time.monotonic()
    sent = flightgear.stream(h, "127.0.0.1", rx.port, speed=100.0)
    elapsed = time.monotonic() - started
    got = [fdm_struct.parse(b) for b in rx.close()]
    assert sent == len(h) == len(got) == 201
    assert elapsed >= h["t_s"].iloc[-1] / 100.0 - 1e-3        # paced, not sent in a burst
    f = {k: np.array([p[k] for p in got]) for k in ("lat_rad", "lon_rad", "alt_m", "phi_rad", "theta_rad",
                                                    "psi_rad", "alpha_rad", "thetadot_rad_per_s",
                                                    "v_north_ft_per_s", "v_east_ft_per_s", "v_down_ft_per_s",
                                                    "v_body_u", "v_body_v", "v_body_w", "climb_rate_ft_per_s",
                                                    "vcas", "agl_m")}
    assert {p.version for p in got} == {24} and {p.warp_s for p in got} == {0}
    assert {p.num_engines for p in got} == {p.num_tanks for p in got} == {p.num_wheels for p in got} == {0}
    # doubles: position as logged
    np.testing.assert_allclose(f["lat_rad"], np.radians(h["lat_deg"]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(f["lon_rad"], np.radians(h["lon_deg"]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(f["alt_m"], h["alt_m"], rtol=0, atol=1e-9)
    # floats: Euler angles of the body wrt NED to float32 precision (~1e-7 rad at pi/2)
    for field, column in (("phi_rad", "roll_deg"), ("theta_rad", "pitch_deg"), ("psi_rad", "yaw_deg"),
                          ("alpha_rad", "alpha_deg")):
        np.testing.assert_allclose(f[field], np.radians(h[column]), rtol=0, atol=1e-6)
    # Euler rates: the slope between neighbouring rows
    theta = np.radians(h["pitch_deg"].to_numpy())
    t = h["t_s"].to_numpy()
    np.testing.assert_allclose(f["thetadot_rad_per_s"][1:-1], (theta[2:] - theta[:-2]) / (t[2:] - t[:-2]),
                               rtol=1e-5, atol=1e-7)
    # Earth-relative velocity in NED and body axes, ft/s: both have the logged |v_ecef|
    speed = h["speed_ecef_m_per_s"].to_numpy()
    ned = np.hypot(np.hypot(f["v_north_ft_per_s"], f["v_east_ft_per_s"]), f["v_down_ft_per_s"]) * 0.3048
    body = np.hypot(np.hypot(f["v_body_u"], f["v_body_v"]), f["v_body_w"]) * 0.3048
    np.testing.assert_allclose(ned, speed, rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(body, speed, rtol=1e-6, atol=1e-4)
    assert np.array_equal(f["climb_rate_ft_per_s"], -f["v_down_ft_per_s"])
    # climbing, and (nearly vertical at first) the velocity is along the body x axis
    assert np.all(f["climb_rate_ft_per_s"][1:] > 0)
    assert np.all(f["v_body_u"][1:] > 0.99 * body[1:] / 0.3048)
    np.testing.assert_allclose(f["vcas"], np.sqrt(2 * h["qbar_Pa"] / 1.225) / (1852 / 3600), rtol=1e-4)
    assert np.all(f["agl_m"] == -9999.0)    # FlightGear uses its own ground elevation


@pytest.fixture(scope="module")
def rcam_history():
    """The first 5 s of the RCAM standard case (51 rows at 10 Hz; flat Earth, no wind)."""
    return run_nominal(RCAM, ["simulation.duration_s=5.0"], history_dt=0.1)[1].history


def _fields(packets):
    """Scalar field -> array over the decoded packets."""
    return {k: np.array([p[k] for p in packets], dtype=float) for k, v in packets[0].items()
            if isinstance(v, (int, float))}


def test_an_aircraft_replays_with_its_own_velocity_sideslip_and_surfaces(rcam_history):
    h = rcam_history
    rx = Receiver()
    sent = flightgear.stream(h, "127.0.0.1", rx.port, speed=1000.0)
    got = [fdm_struct.parse(b) for b in rx.close()]
    assert sent == len(h) == len(got) == 51
    f = _fields(got)
    np.testing.assert_allclose(f["lat_rad"], np.radians(h["lat_deg"]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(f["lon_rad"], np.radians(h["lon_deg"]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(f["alt_m"], h["alt_m"], rtol=0, atol=1e-9)
    for field, column in (("phi_rad", "roll_deg"), ("theta_rad", "pitch_deg"), ("psi_rad", "yaw_deg"),
                          ("alpha_rad", "alpha_deg"), ("beta_rad", "beta_deg")):
        np.testing.assert_allclose(f[field], np.radians(h[column]), rtol=0, atol=1e-6)
    # the logged NED velocity, to float32 precision (|v| ~ 280 ft/s: ~2e-5 ft/s)
    for axis in ("north", "east", "down"):
        np.testing.assert_allclose(f[f"v_{axis}_ft_per_s"], h[f"v_{axis}_m_per_s"] / FT, rtol=0, atol=1e-4)
    assert np.array_equal(f["climb_rate_ft_per_s"], -f["v_down_ft_per_s"])
    # no wind: the Earth-relative body velocity is the air-relative u, v, w
    for field, column in (("v_body_u", "u_b_m_per_s"), ("v_body_v", "v_b_m_per_s"), ("v_body_w", "w_b_m_per_s")):
        np.testing.assert_allclose(f[field], h[column] / FT, rtol=0, atol=1e-4)
    # constant density 1.225: the equivalent airspeed is the true airspeed
    np.testing.assert_allclose(f["vcas"], h["airspeed_m_per_s"] / (1852 / 3600), rtol=1e-6)
    # stabiliser -0.1 rad over 25 deg, aileron and rudder 0; two running engines
    np.testing.assert_allclose(f["elevator"], h["elevator_deg"] / 25.0, rtol=1e-6)
    assert np.all(f["elevator"] < 0) and not f["left_aileron"].any() and not f["rudder"].any()
    assert {p.num_engines for p in got} == {2}
    assert {tuple(int(e) for e in p.eng_state) for p in got} == {(2, 2, 0, 0)}
    assert {p.num_tanks for p in got} == {p.num_wheels for p in got} == {0}


def test_aircraft_surfaces_are_normalised_with_flightgear_signs(rcam_history):
    h = rcam_history.iloc[:3].copy()
    h["elevator_deg"] = [-30.0, 5.0, 12.5]
    h["aileron_deg"] = [5.0, -25.0, 40.0]
    h["rudder_deg"] = [-6.0, 15.0, 30.0]
    got = [fdm_struct.parse(b) for _, b in flightgear.packets(h)]
    f = _fields(got)
    np.testing.assert_allclose(f["elevator"], [-1.0, 0.2, 0.5], rtol=1e-7)          # clipped at -25 deg
    np.testing.assert_allclose(f["right_aileron"], [0.2, -1.0, 1.0], rtol=1e-7)     # trailing edge down +
    np.testing.assert_allclose(f["left_aileron"], [-0.2, 1.0, -1.0], rtol=1e-7)
    np.testing.assert_allclose(f["rudder"], [-0.2, 0.5, 1.0], rtol=1e-7)
    mine = _fields([fdm_struct.parse(b) for _, b in flightgear.packets(h, full_deflection_deg={"aileron": 50.0})])
    np.testing.assert_allclose(mine["right_aileron"], [0.1, -0.5, 0.8], rtol=1e-7)
    np.testing.assert_allclose(mine["elevator"], f["elevator"], rtol=0)
    mirrored = _fields([fdm_struct.parse(b) for _, b in flightgear.packets(h, full_deflection_deg={"aileron": -25})])
    np.testing.assert_allclose(mirrored["left_aileron"], f["right_aileron"], rtol=0)


def test_a_launcher_sends_no_surfaces_engines_or_sideslip(short_history):
    got = [fdm_struct.parse(b) for _, b in flightgear.packets(short_history.iloc[:20])]
    f = _fields(got)
    for field in ("beta_rad", "elevator", "left_aileron", "right_aileron", "rudder", "num_engines"):
        assert not f[field].any(), field


def test_nominal_streams_an_aircraft(tmp_path, capsys):
    rx = Receiver()
    status = main(["nominal", RCAM, "--set", "simulation.duration_s=2.0", "--out", str(tmp_path / "out"),
                   "--no-plot", "--flightgear", f"127.0.0.1:{rx.port}", "--flightgear-speed", "1000"])
    got = [fdm_struct.parse(b) for b in rx.close()]
    assert status == 0
    assert f"flightgear: sent 21 packets to 127.0.0.1:{rx.port}" in capsys.readouterr().err
    assert len(got) == 21
    h = pd.read_parquet(tmp_path / "out" / "history.parquet")
    np.testing.assert_allclose([p.lat_rad for p in got], np.radians(h["lat_deg"]), rtol=0, atol=1e-15)
    np.testing.assert_allclose([p.v_north_ft_per_s for p in got], h["v_north_m_per_s"] / FT, rtol=0, atol=1e-4)
    assert {p.num_engines for p in got} == {2}


def test_packets_are_flightgear_v24_and_any_history_table_replays():
    h = synthetic_flight(t_end_s=2.0)
    out = list(flightgear.packets(h, start_unix_s=1.7e9))
    assert [t for t, _ in out] == list(h["t_s"])
    assert {len(b) for _, b in out} == {408}                    # sizeof(FGNetFDM) v24
    assert out[0][1][:4] == (24).to_bytes(4, "big")             # network byte order
    last = fdm_struct.parse(out[-1][1])
    assert last.cur_time_s == 1_700_000_002
    assert last.theta_rad == pytest.approx(np.radians(h["pitch_deg"].iloc[-1]), abs=1e-6)


def test_one_row_and_repeated_times_give_zero_euler_rates():
    h = synthetic_flight(t_end_s=1.0)
    one = fdm_struct.parse(next(flightgear.packets(h.iloc[:1]))[1])
    assert (one.phidot_rad_per_s, one.thetadot_rad_per_s, one.psidot_rad_per_s) == (0.0, 0.0, 0.0)
    twice = h.iloc[[0, 0]]
    assert all(fdm_struct.parse(b).thetadot_rad_per_s == 0.0 for _, b in flightgear.packets(twice))


class FakeTime:
    """A clock that only moves when slept on, and oversleeps every sleep by ``late`` seconds."""

    def __init__(self, late=0.0):
        self.now, self.late, self.sleeps = 1000.0, late, []

    def clock(self):
        return self.now

    def sleep(self, seconds):
        self.sleeps.append(seconds)
        self.now += seconds + self.late


def _fake_packets(times):
    def packets(history, start_unix_s=0.0, full_deflection_deg=None):
        for t in times:
            yield t, b"packet"
    return packets


@pytest.mark.parametrize("speed", [1.0, 2.0, 0.5])
def test_packet_k_goes_at_start_plus_t_k_over_speed_without_drift(monkeypatch, speed):
    times = [0.0, 0.1, 0.25, 0.5, 2.0, 2.0, 3.5]
    monkeypatch.setattr(flightgear, "packets", _fake_packets(times))
    fake = FakeTime(late=0.004)
    rx = Receiver()
    assert flightgear.stream(None, "127.0.0.1", rx.port, speed=speed, sleep=fake.sleep, clock=fake.clock) == 7
    assert rx.close() == [b"packet"] * 7
    # each sleep aims at the schedule from the start: the 4 ms oversleep is never accumulated
    targets = [1000.0 + t / speed for t in times]
    expected = [targets[1] - 1000.0] + [targets[k] - (targets[k - 1] + 0.004)
                                        for k in range(2, 7) if times[k] > times[k - 1]]
    assert fake.sleeps == pytest.approx(expected, abs=1e-12)
    assert fake.now == pytest.approx(targets[-1] + 0.004, abs=1e-12)


def test_a_late_sender_does_not_sleep(monkeypatch):
    monkeypatch.setattr(flightgear, "packets", _fake_packets([0.0, 0.1, 0.2]))
    fake = FakeTime()
    ticks = iter([0.0, 0.0, 0.5, 1.0])              # the start, then every packet found already due
    rx = Receiver()
    sent = flightgear.stream(None, "127.0.0.1", rx.port, sleep=fake.sleep, clock=lambda: next(ticks))
    assert sent == len(rx.close()) == 3 and fake.sleeps == []


def test_ctrl_c_while_streaming_is_an_interruption(monkeypatch):
    monkeypatch.setattr(flightgear, "packets", _fake_packets([0.0, 1.0, 2.0, 3.0]))
    fake = FakeTime()

    def sleep(seconds):
        if len(fake.sleeps) == 1:
            raise KeyboardInterrupt
        fake.sleep(seconds)

    rx = Receiver()
    with pytest.raises(KeyboardInterrupt):
        flightgear.stream(None, "127.0.0.1", rx.port, sleep=sleep, clock=fake.clock)
    assert len(rx.close()) == 2


def test_ctrl_c_stops_the_replay_of_bellerophon_nominal(tmp_path):
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(120)
    proc = subprocess.Popen([sys.executable, "-m", "bellerophon", "nominal", "--no-plot", "--set", SHORT,
                             "--flightgear", f"127.0.0.1:{rx.getsockname()[1]}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    rx.recv(4096)                                   # the replay has started (real time: 20 s to go)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    rx.close()
    assert proc.returncode == 130
    assert out.startswith("B1: ") and (tmp_path / "out" / "nominal" / "history.parquet").exists()
    assert err.endswith("Ctrl-C stops\nbellerophon: interrupted\n") and "Traceback" not in err


def test_nominal_streams_after_writing_its_files(tmp_path, capsys):
    rx = Receiver()
    status = main(["nominal", "--no-plot", "--set", SHORT, "--out", str(tmp_path / "out"),
                   "--flightgear", f"127.0.0.1:{rx.port}", "--flightgear-speed", "100"])
    got = rx.close()
    assert status == 0
    assert (tmp_path / "out" / "history.parquet").exists()
    err = capsys.readouterr().err
    assert f"flightgear: sent 201 packets to 127.0.0.1:{rx.port}" in err
    assert len(got) == 201


@pytest.mark.parametrize("text", ["localhost:5500", "127.0.0.1:1", "[::1]:65535", "fg.example.org:5500"])
def test_parse_endpoint(text):
    host, port = flightgear.parse_endpoint(text)
    assert f"{host}:{port}" == text.replace("[", "").replace("]", "")


@pytest.mark.parametrize("args, key", [
    (["--flightgear", "nonsense"], "--flightgear"),
    (["--flightgear", "localhost"], "--flightgear"),
    (["--flightgear", ":5500"], "--flightgear"),
    (["--flightgear", "localhost:0"], "--flightgear"),
    (["--flightgear", "localhost:65536"], "--flightgear"),
    (["--flightgear", "localhost:55OO"], "--flightgear"),
    (["--flightgear", "no-such-host.invalid:5500"], "--flightgear"),
    (["--flightgear", "localhost:5500", "--flightgear-speed", "0"], "--flightgear-speed"),
    (["--flightgear", "localhost:5500", "--flightgear-speed", "-2"], "--flightgear-speed"),
    (["--flightgear", "localhost:5500", "--flightgear-speed", "nan"], "--flightgear-speed"),
    (["--flightgear", "localhost:5500", "--flightgear-speed", "inf"], "--flightgear-speed"),
    (["--flightgear-speed", "2"], "--flightgear-speed"),
])
def test_bad_flightgear_input_costs_no_flight(tmp_path, capsys, monkeypatch, args, key):
    def refuse(*a, **k):
        raise AssertionError("flew before --flightgear was checked")
    monkeypatch.setattr(simulate, "run_flight", refuse)
    assert main(["nominal", "--out", str(tmp_path / "out")] + args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f": {key}: " in err and err.startswith("bellerophon: error: ")
    assert not (tmp_path / "out").exists()


def test_a_send_failure_is_one_input_error():
    # a broadcast address without SO_BROADCAST: the kernel refuses the datagram
    with pytest.raises(InputError, match=r"--flightgear: cannot send to 255.255.255.255:5500: "):
        flightgear.stream(synthetic_flight(t_end_s=0.2), "255.255.255.255", 5500, speed=1e6)


def test_the_command_line_refuses_a_bad_endpoint_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "bellerophon", "nominal", "--flightgear", "nonsense"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == ("bellerophon: error: <command line>: --flightgear: expected HOST:PORT with a port "
                           "1-65535, e.g. localhost:5500, got 'nonsense'\n")
    assert proc.stdout == "" and not (tmp_path / "out").exists()


@pytest.mark.parametrize("name, rolls_right", [("rcam", False), ("b747", True), ("beech99", True)])
def test_ailerons_are_shown_the_way_each_model_rolls(name, rolls_right):
    """A right roll raises the right aileron (FGNetFDM: right_aileron < 0). The RCAM's positive
    aileron rolls left, the 747's and Beech 99's roll right: nominal mirrors the latter two."""
    from bellerophon.params.pack_aircraft import aircraft_models
    from bellerophon.vehicle import load_vehicle
    root = Path(__file__).resolve().parents[2] / "trajectories"
    full = flightgear.aircraft_full_deflection(aircraft_models(load_vehicle(root / name))[0].aero)
    assert full == {"aileron": -25.0 if rolls_right else 25.0}
    col = {"elevator_deg": np.zeros(1), "aileron_deg": np.array([5.0]), "rudder_deg": np.zeros(1)}
    shown = flightgear.surfaces(col, full)
    assert bool(shown["right_aileron"][0] < 0.0) is rolls_right and shown["left_aileron"][0] == -shown["right_aileron"][0]
