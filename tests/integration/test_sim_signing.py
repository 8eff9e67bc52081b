"""MAVLink 2 signing against our simulator, as ArduPilot enforces it (issue 26 point 5): the
signed commands work on a port that is not USB, unsigned and wrong-key ones end in one line
naming signing with the mission unchanged, ``signing setup`` over the USB port gives a
keyless vehicle our key, replays and stale timestamps are dropped and counted, and
pymavlink's own signing code is the independent check both ways."""

from __future__ import annotations

import contextlib
import hashlib
import socket
import time
from pathlib import Path

import pytest

from gcs_planner.cli import main
from gcs_planner.link.mav import mavlink, mavutil
from gcs_planner.link.signing_keys import load_key, timestamp_now, timestamp_path
from gcs_planner.link.sim import SimConfig
from gcs_planner.link.sim.signing_gate import ONE_MINUTE, SigningGate
from gcs_planner.mission import save_mission
from gcs_planner.testing import BOOTED, run_simulator
from gcs_planner.testing import sample_waypoints as waypoints
from gcs_planner.vehicles.ardupilot_modes import CopterMode

PASSPHRASE = "interop passphrase"


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["--quiet", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _key(capsys, name: str) -> bytes:
    assert _run(capsys, "key", "new", name)[0] == 0
    return load_key(name).secret


def _errors(err: str) -> list[str]:
    return [line for line in err.splitlines() if line and not line.startswith("warning:")]


def test_signed_commands_work_on_the_telemetry_port_and_unsigned_or_wrong_key_fail(
        tmp_path, capsys):
    ours = _key(capsys, "ours")
    _key(capsys, "theirs")
    first, second = tmp_path / "first.waypoints", tmp_path / "second.waypoints"
    save_mission(waypoints(5), first)
    save_mission(waypoints(2), second)
    with run_simulator(SimConfig(signing_key=ours, **BOOTED)) as sim:
        telemetry = sim.monitor  # port 1: not USB
        assert telemetry is not None
        code, out, _ = _run(capsys, "upload", str(first), "--connect", telemetry,
                            "--sign", "ours", "--timeout", "3")
        assert code == 0 and "verified" in out
        for sign in ([], ["--sign", "theirs"]):
            code, out, err = _run(capsys, "upload", str(second), "--connect", telemetry,
                                  "--timeout", "2", *sign)
            errors = _errors(err)
            assert code == 1 and len(errors) == 1 and "signing" in errors[0], err
        back = tmp_path / "back.waypoints"
        code, _, _ = _run(capsys, "download", "--connect", telemetry, "--sign", "ours",
                          "--out", str(back), "--timeout", "3")
        assert code == 0
        stats = sim.server.signing.stats()
    lines = back.read_text().splitlines()
    assert len(lines) == 1 + 1 + 5  # header, home row, the 5 items of the signed upload
    assert stats.good > 0 and stats.unsigned > 0 and stats.bad_signature > 0


def test_signing_setup_over_usb_then_signed_traffic_works_on_the_other_port(tmp_path, capsys):
    key = _key(capsys, "ours")
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(3), path)
    with run_simulator(SimConfig(**BOOTED)) as sim:
        assert not sim.server.signing.active
        code, out, err = _run(capsys, "signing", "setup", "--connect", sim.connection,
                              "--key", "ours", "--force", "--timeout", "3")
        assert code == 0 and "signed traffic verified" in out, err
        assert sim.server.signing.key == key
        assert sim.monitor is not None
        code, out, err = _run(capsys, "upload", str(path), "--connect", sim.monitor,
                              "--timeout", "2")
        assert code == 1 and "signing" in _errors(err)[0]
        code, out, _ = _run(capsys, "upload", str(path), "--connect", sim.monitor,
                            "--sign", "ours", "--timeout", "3")
        assert code == 0 and "verified" in out
        code, out, err = _run(capsys, "signing", "remove", "--connect", sim.connection,
                              "--force", "--timeout", "3")
        assert code == 0 and "no longer signs" in out, err
        assert not sim.server.signing.active
        code, out, _ = _run(capsys, "upload", str(path), "--connect", sim.monitor,
                            "--timeout", "3")
        assert code == 0 and "verified" in out


def _passphrase_key(capsys, monkeypatch, name: str = "mp") -> bytes:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO(PASSPHRASE + "\n"))
    assert _run(capsys, "key", "import", name, "--passphrase")[0] == 0
    return load_key(name).secret


def _pymavlink(secret: bytes | None, *, link_id: int, timestamp: int):
    """pymavlink's own packer/parser, signing with ``secret`` (the independent check)."""
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    if secret is not None:
        mav.signing.secret_key = secret
        mav.signing.link_id = link_id
        mav.signing.timestamp = timestamp
        mav.signing.sign_outgoing = True
    return mav


def _param_request(mav) -> bytes:
    return bytes(mavlink.MAVLink_param_request_read_message(1, 1, b"RTL_ALT", -1).pack(mav))


def _answers(sock: socket.socket, parser, wait_s: float) -> list:
    """PARAM_VALUEs for RTL_ALT that arrive within ``wait_s``, as ``parser`` decodes them
    (it drops what it cannot verify)."""
    found, end = [], time.monotonic() + wait_s
    while time.monotonic() < end:
        sock.settimeout(max(0.01, end - time.monotonic()))
        try:
            data = sock.recv(4096)
        except TimeoutError:
            break
        try:
            msgs = parser.parse_buffer(data) or []
        except mavlink.MAVError:
            continue
        found += [m for m in msgs if m.get_type() == "PARAM_VALUE"
                  and m.param_id == "RTL_ALT"]
    return found


def _until(check, wait_s: float = 3.0) -> bool:
    end = time.monotonic() + wait_s
    while time.monotonic() < end:
        if check():
            return True
        time.sleep(0.02)
    return check()


def test_a_replayed_packet_is_dropped_and_counted_and_pymavlink_verifies_the_answers(
        capsys, monkeypatch):
    secret = _passphrase_key(capsys, monkeypatch)
    assert secret == hashlib.sha256(PASSPHRASE.encode()).digest()
    with run_simulator(SimConfig(signing_key=secret, **BOOTED)) as sim, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        assert sim.monitor is not None
        address = ("127.0.0.1", int(sim.monitor.rpartition(":")[2]))
        gate = sim.server.signing
        sender = _pymavlink(secret, link_id=7, timestamp=timestamp_now())
        checker = _pymavlink(secret, link_id=8, timestamp=timestamp_now())
        checker.signing.sign_outgoing = False
        checker.signing.allow_unsigned_callback = None  # strict: signed with the key only
        packet = _param_request(sender)
        sock.sendto(packet, address)
        answers = _answers(sock, checker, 3.0)
        assert answers and all(m.get_signed() for m in answers)
        assert answers[0].param_value == 1500.0 and gate.stats().good == 1

        sock.sendto(packet, address)  # the same bytes again: a replay
        assert _until(lambda: gate.stats().replayed == 1)
        assert _answers(sock, checker, 0.5) == []
        sock.sendto(_param_request(sender), address)  # the stream moves on: answered
        assert _answers(sock, checker, 3.0)

        wrong = _pymavlink(hashlib.sha256(b"another").digest(), link_id=7,
                           timestamp=timestamp_now())
        sock.sendto(_param_request(wrong), address)
        sock.sendto(_param_request(_pymavlink(None, link_id=0, timestamp=0)), address)
        stale = _pymavlink(secret, link_id=9, timestamp=timestamp_now() - 2 * ONE_MINUTE)
        sock.sendto(_param_request(stale), address)  # a new stream two minutes behind
        assert _until(lambda: gate.stats().dropped == 4)
        assert _answers(sock, checker, 0.5) == []
        stats = gate.stats()
    assert (stats.good, stats.replayed, stats.bad_signature, stats.unsigned,
            stats.too_old) == (2, 1, 1, 1, 1)


def test_unsigned_packets_pass_on_the_usb_port_and_counts_say_so(capsys):
    key = _key(capsys, "ours")
    with run_simulator(SimConfig(signing_key=key, **BOOTED)) as sim:
        conn = mavutil.mavlink_connection(sim.connection, source_system=255,
                                          source_component=190)
        try:
            conn.mav.param_request_read_send(1, 1, b"RTL_ALT", -1)
            got = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=3.0)
        finally:
            conn.close()
        assert got is not None and got.param_value == 1500.0
        stats = sim.server.signing.stats()
    assert stats.usb_passed >= 1 and stats.dropped == 0


def test_timestamps_persist_across_two_runs_in_a_row(tmp_path, capsys, monkeypatch):
    """The second run starts above the first's last timestamp even with the clock set two
    minutes back: its first packets, sent before it hears the vehicle, are not dropped as too
    old for a new stream. Without the kept timestamp they are (the run then recovers: the
    vehicle's signed packets move our timestamp up to its own, as pymavlink does)."""
    from gcs_planner.link import signing_keys

    _key(capsys, "ours")
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(2), path)
    argv = ("upload", str(path), "--sign", "ours", "--timeout", "3")
    with run_simulator(SimConfig(signing_key=load_key("ours").secret, **BOOTED)) as sim:
        assert sim.monitor is not None
        assert _run(capsys, *argv, "--connect", sim.monitor)[0] == 0
        first = int(timestamp_path().read_text())
        real = signing_keys.timestamp_now
        monkeypatch.setattr(signing_keys, "timestamp_now",
                            lambda unix_s=None: real(unix_s) - 2 * ONE_MINUTE)
        assert _run(capsys, *argv, "--connect", sim.monitor)[0] == 0
        second = int(timestamp_path().read_text())
        assert second > first
        assert sim.server.signing.stats().too_old == 0
        timestamp_path().unlink()  # without the kept timestamp the clock's word is taken
        assert _run(capsys, *argv, "--connect", sim.monitor)[0] == 0
        assert sim.server.signing.stats().too_old > 0


def test_our_signing_and_pymavlinks_accept_each_other(capsys, monkeypatch):
    """Interop: a key imported from a passphrase signs as pymavlink does with the same
    passphrase (MAVProxy's SHA-256), in both directions."""
    from gcs_planner.link.signing import LinkSigning, enable_signing

    secret = _passphrase_key(capsys, monkeypatch)
    ours = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    enable_signing(ours, LinkSigning(load_key("mp")), timestamp=timestamp_now(), link_id=3)
    theirs = _pymavlink(hashlib.sha256(PASSPHRASE.encode()).digest(), link_id=4,
                        timestamp=timestamp_now())
    theirs.signing.allow_unsigned_callback = None
    heartbeat = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4, 3)
    packet = bytearray(heartbeat.pack(ours))
    assert theirs.check_signature(packet, 255, 190)
    decoded = theirs.decode(bytearray(heartbeat.pack(ours)))
    assert decoded.get_signed()
    back = ours.decode(bytearray(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(theirs)))
    assert back.get_signed() and ours.signing.goodsig_count == 1

    gate = SigningGate(secret, usb=())  # on GPS time, as the sim with a 3D fix
    signed = ours.decode(bytearray(heartbeat.pack(theirs)))  # as the sim's parser sees it
    assert gate.accept(signed, 1) and gate.stats().good == 1


ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 120
"""

COMMANDS = {
    "download": ["download", "--out", "{tmp}/d.waypoints", "--connect", "{url}"],
    "clear": ["clear", "--connect", "{url}"],
    "status": ["status", "--connect", "{url}"],
    "mode": ["mode", "{mode}", "--connect", "{url}"],  # LOITER signed, then ALT_HOLD
    "param": ["param", "get", "RTL_ALT", "--connect", "{url}"],
    "fence": ["fence", "download", "--connect", "{url}"],
    "rally": ["rally", "clear", "--connect", "{url}"],
    "plan --upload": ["plan", "{tmp}/req.toml", "--out", "{tmp}/p.waypoints",
                      "--upload", "{url}"],
}


@pytest.fixture(scope="module")
def signing_sim(tmp_path_factory):
    """One vehicle with key ``ours`` for the commands below (the key made in each test's
    own config folder from the same bytes)."""
    secret = hashlib.sha256(b"commands").digest()
    with run_simulator(SimConfig(signing_key=secret, **BOOTED)) as sim:
        yield sim, secret


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n.startswith("plan")
                                  else n for n in COMMANDS])
def test_every_connecting_command_signs_and_fails_naming_signing_without(
        name, signing_sim, tmp_path, capsys):
    from gcs_planner.link.signing_keys import import_key

    sim, secret = signing_sim
    import_key("ours", secret)
    (tmp_path / "req.toml").write_text(ROUTE)
    argv = [a.format(tmp=tmp_path, url=sim.monitor, mode="LOITER") for a in COMMANDS[name]]
    before = sim.server.signing.stats()
    code, _, err = _run(capsys, *argv, "--sign", "ours", "--timeout", "3")
    assert code == 0, err
    after = sim.server.signing.stats()
    assert after.good > before.good and after.dropped == before.dropped
    argv = [a.format(tmp=tmp_path, url=sim.monitor, mode="ALT_HOLD") for a in COMMANDS[name]]
    code, _, err = _run(capsys, *argv, "--timeout", "1.5")
    assert sim.server.signing.stats().unsigned > after.unsigned  # all it sent: dropped
    if name == "status":  # reads what the vehicle broadcasts, which needs no signing
        assert code == 0
        return
    errors = _errors(err)
    assert code == 1 and len(errors) == 1 and "signing" in errors[0], err
    if name == "mode":
        with sim.server.lock:
            assert sim.vehicle.mode == CopterMode.LOITER  # unchanged by the unsigned one


def test_terrain_serve_signs_its_requests_and_answers(signing_sim, capsys):
    from gcs_planner.link.signing_keys import import_key

    sim, secret = signing_sim
    import_key("ours", secret)
    before = sim.server.signing.stats()
    code, out, err = _run(capsys, "terrain", "serve", "--connect", sim.monitor, "--sign",
                          "ours", "--duration", "1.5", "--timeout", "3")
    assert code == 0 and "served" in out, err
    after = sim.server.signing.stats()
    assert after.good > before.good and after.dropped == before.dropped
    _run(capsys, "terrain", "serve", "--connect", sim.monitor, "--duration", "1",
         "--timeout", "3")
    assert sim.server.signing.stats().unsigned > after.unsigned


FLEET = Path(__file__).resolve().parents[2] / "missions" / "fleet.toml"


@pytest.mark.slow
def test_a_fleet_upload_signs_every_vehicles_link_with_one_key(tmp_path, capsys):
    """One ``--sign`` for the whole fleet: one operator, one key given to each vehicle."""
    key = _key(capsys, "ours")
    source = tmp_path / "fleet.toml"
    source.write_text(FLEET.read_text())
    with contextlib.ExitStack() as stack:
        sims = {name: stack.enter_context(run_simulator(SimConfig(signing_key=key, **BOOTED)))
                for name in ("alpha", "bravo", "charlie")}
        connect = [f"{name}={sim.monitor}" for name, sim in sims.items()]
        argv = ["plan", str(source), "--agents", "16", "--iterations", "60", "--upload",
                *(a for c in connect for a in ("--connect", c)), "--timeout", "3"]
        code, _, err = _run(capsys, *argv, "--sign", "ours")
        assert code == 0, err
        for sim in sims.values():
            stats = sim.server.signing.stats()
            assert stats.good > 0 and stats.dropped == 0
        code, out, err = _run(capsys, *argv)
        assert code == 1 and "signing" in out + err


ROOT = Path(__file__).resolve().parents[2]


def test_sim_key_from_the_cli_enforces_signing_and_prints_its_counts(tmp_path, capsys):
    import signal
    import subprocess
    import sys

    from gcs_planner.link import free_udp_port

    _key(capsys, "ours")
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(3), path)
    ports = [free_udp_port(), free_udp_port()]
    proc = subprocess.Popen(
        [sys.executable, "-m", "gcs_planner", "sim", "--key", "ours",
         *[a for p in ports for a in ("--listen", f"udpin:127.0.0.1:{p}")]],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        telemetry = f"udpout:127.0.0.1:{ports[1]}"
        code, out, err = _run(capsys, "upload", str(path), "--connect", telemetry,
                              "--sign", "ours", "--timeout", "15")
        assert code == 0 and "verified" in out, err
        code, _, err = _run(capsys, "upload", str(path), "--connect", telemetry,
                            "--timeout", "2")
        assert code == 1 and "signing" in _errors(err)[0]
        proc.send_signal(signal.SIGINT)
        _, sim_err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    text = sim_err.decode()
    assert proc.returncode == 0, text
    assert "signing with key ours (fingerprint" in text
    assert f"USB ports, which accept unsigned packets: udpin:127.0.0.1:{ports[0]}" in text
    counts = next(line for line in text.splitlines() if line.startswith("signing key"))
    assert " good, " in counts and "0 dropped" not in counts and "unsigned" in counts
    assert load_key("ours").secret.hex() not in text


@pytest.mark.parametrize("argv, expected", [
    (["--key", "nosuchkey"], "no key 'nosuchkey'"),
    (["--usb", "2"], "--usb 2: there are 2 --listen ports"),
])
def test_sim_refuses_a_missing_key_or_a_usb_port_it_does_not_have(argv, expected, capsys):
    code, _, err = _run(capsys, "sim", "--listen", "udpin:127.0.0.1:9", "--listen",
                        "udpin:127.0.0.1:10", *argv)
    errors = _errors(err)
    assert code == 2 and len(errors) == 1 and expected in errors[0], err


def _forms(secret: bytes) -> list[str]:
    import base64

    return [secret.hex(), secret.hex().upper(), base64.b64encode(secret).decode().rstrip("="),
            base64.urlsafe_b64encode(secret).decode().rstrip("="), str(list(secret))[1:-1]]


def test_the_signing_json_documents_hold_no_key_bytes(capsys):
    import json

    from gcs_planner.app import keys
    from gcs_planner.app.serialize.keys import key_json, key_list_json, signed_json
    from gcs_planner.app.vehicle import Connection

    secret = _key(capsys, "ours")
    with run_simulator(SimConfig(**BOOTED)) as sim:
        signed = keys.setup_signing(Connection(sim.connection, heartbeat_s=5.0,
                                               transfer_s=3.0), "ours", force=True)
        code, out, err = _run(capsys, "signing", "setup", "--connect", sim.connection,
                              "--key", "ours", "--force", "--json", "--timeout", "3")
        assert code == 0, err
    doc = signed_json("signing setup", signed)
    assert doc == signed_json("signing setup", signed)  # the schema the CLI prints
    assert doc["key"]["fingerprint"] == load_key("ours").fingerprint and doc["verified"]
    assert set(json.loads(out)) == set(doc)
    listed = key_list_json(keys.keys_folder(), keys.list_keys())
    assert listed["keys"] == [key_json(k) for k in keys.list_keys()]
    text = json.dumps(doc) + json.dumps(listed) + out + err
    assert [f for f in _forms(secret) if f in text] == []


def _vehicle_heartbeats(conn, wait_s: float) -> list[bool]:
    """Whether each vehicle HEARTBEAT heard within ``wait_s`` carried a signature."""
    from gcs_planner.link.mav import carries_signature

    seen, end = [], time.monotonic() + wait_s
    while time.monotonic() < end:
        msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3)
        if msg is not None and msg.get_srcSystem() == 1:
            seen.append(carries_signature(msg))
    return seen


def test_setup_signing_on_the_telemetry_port_behaves_as_sitl_measured():
    """ArduCopter SITL (May 2025): an unsigned SETUP_SIGNING on SERIAL1 gives a keyless
    vehicle the key; once it has one, an unsigned all-zero one there is ignored."""
    key = hashlib.sha256(b"telemetry").digest()
    with run_simulator(SimConfig(**BOOTED)) as sim:
        conn = mavutil.mavlink_connection(sim.monitor, source_system=255,
                                          source_component=190)
        try:
            conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, 8, 0, 0, 4)
            assert _vehicle_heartbeats(conn, 1.5)[-1:] == [False]
            conn.mav.setup_signing_send(1, 1, list(key), timestamp_now())
            assert _vehicle_heartbeats(conn, 2.5)[-1:] == [True]
            conn.mav.setup_signing_send(1, 1, [0] * 32, 0)
            assert _vehicle_heartbeats(conn, 2.5)[-1:] == [True]
        finally:
            conn.close()
        stats = sim.server.signing.stats()
    assert sim.server.signing.key == key and stats.setups == 1 and stats.unsigned >= 1
