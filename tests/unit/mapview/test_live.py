"""The live map's server on 127.0.0.1: a real HTTP client reads the page and the
Server-Sent Events, the states come at least twice a second and in order, the streams end
and the port is free again when it stops, and a taken port is one line naming --map-port."""

from __future__ import annotations

import http.client
import json
import socket
import threading
import time

import pytest

from gcs_planner.app.live_map import check_map_options
from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.mapview.live import PERIOD_S, LatestState, LiveServer, live_extra


def _events(port: int, count: int, timeout_s: float = 5.0) -> list[tuple[str, dict, float]]:
    """The first ``count`` events of /events: (event name, data, when received)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout_s)
    conn.request("GET", "/events")
    response = conn.getresponse()
    assert response.status == 200
    assert response.getheader("Content-Type") == "text/event-stream"
    out: list[tuple[str, dict, float]] = []
    name, data = "message", ""
    try:
        while len(out) < count:
            line = response.fp.readline().decode()
            if not line:
                break  # the server ended the stream
            line = line.rstrip("\n")
            if line.startswith("event: "):
                name = line[7:]
            elif line.startswith("data: "):
                data = line[6:]
            elif line == "" and data:
                out.append((name, json.loads(data), time.monotonic()))
                name, data = "message", ""
    finally:
        conn.close()
    return out


def _get(port: int, path: str) -> tuple[int, str, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
    try:
        conn.request("GET", path)
        response = conn.getresponse()
        return response.status, response.getheader("Content-Type") or "", response.read()
    finally:
        conn.close()


def test_the_page_and_the_newest_states_are_served_at_least_twice_a_second():
    state = LatestState()
    with LiveServer("<html>the page</html>", state) as server:
        assert server.url == f"http://127.0.0.1:{server.port}/" and server.port > 0
        assert _get(server.port, "/") == (200, "text/html; charset=utf-8",
                                          b"<html>the page</html>")
        assert _get(server.port, "/nowhere")[0] == 404
        assert _get(server.port, "/favicon.ico")[0] == 204  # no failed request in a browser
        state.publish({"lat": 46.0, "lon": -29.9, "n": 1})
        events = _events(server.port, 5)
        assert [e[1] for e in events] == [{"lat": 46.0, "lon": -29.9, "n": 1}] * 5
        gaps = [b[2] - a[2] for a, b in zip(events, events[1:], strict=False)]
        assert max(gaps) < 0.5 and max(gaps) <= PERIOD_S + 0.15  # unchanged: re-sent

        def move() -> None:
            for n in range(2, 40):
                state.publish({"lat": 46.0 + n * 1e-4, "lon": -29.9, "n": n})
                time.sleep(0.02)

        mover = threading.Thread(target=move)
        mover.start()
        seen = [e[1]["n"] for e in _events(server.port, 6)]
        mover.join()
        assert seen == sorted(seen) and seen[-1] > seen[0]  # the newest, in order
        code, kind, body = _get(server.port, "/state")
        assert code == 200 and json.loads(body)["n"] == 39


def test_stop_ends_every_stream_and_frees_the_port():
    state = LatestState()
    server = LiveServer("page", state).start()
    port = server.port
    state.publish({"n": 1})
    got: list[list[tuple[str, dict, float]]] = []
    reader = threading.Thread(target=lambda: got.append(_events(port, 100)))
    reader.start()
    time.sleep(0.6)
    stopped_at = time.monotonic()
    server.stop()
    reader.join(timeout=5)
    assert not reader.is_alive()
    assert time.monotonic() - stopped_at < 2.0
    names = [name for name, _, _ in got[0]]
    assert names[0] == "message" and names[-1] == "end"  # the page knows the flight is over
    with socket.socket() as probe:  # free again: a server of ours may listen there now
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        probe.bind(("127.0.0.1", port))
        probe.listen()
    with pytest.raises(OSError):
        _get(port, "/")


def test_a_port_in_use_is_one_input_error_naming_map_port():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(InputError) as caught:
            LiveServer("page", LatestState(), port=port).start()
    text = str(caught.value)
    assert "--map-port" in text and str(port) in text and "in use" in text
    assert len(text.splitlines()) == 1


def test_status_map_on_a_taken_port_exits_2_with_one_line(capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code = main(["status", "--connect", "udpout:127.0.0.1:9", "--map-port", str(port),
                     "--timeout", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "--map-port" in err[0] and str(port) in err[0]


def test_listening_beyond_loopback_is_warned_and_a_bad_port_refused():
    warned: list[str] = []
    assert check_map_options(None, None, warned.append) == ("127.0.0.1", 0)
    assert check_map_options("localhost", 8123, warned.append) == ("localhost", 8123)
    assert warned == []
    assert check_map_options("0.0.0.0", 0, warned.append) == ("0.0.0.0", 0)
    assert len(warned) == 1 and "0.0.0.0" in warned[0]
    with pytest.raises(InputError, match="--map-port"):
        check_map_options(None, 70000)


def test_the_live_layer_names_its_event_stream_and_carries_its_script():
    extra = live_extra()
    assert extra.name == "live" and extra.data["events"] == "/events"
    assert "new EventSource(cfg.events)" in extra.script
    assert "http" not in extra.script.replace("the server", "")  # fetches nothing else


def test_status_map_streams_the_vehicle_from_our_simulator_until_told_to_stop(sim_udp):
    from gcs_planner.app.live_map import serve_status_map
    from gcs_planner.app.vehicle import Connection
    from gcs_planner.mission import Home
    from gcs_planner.testing.background import BackgroundCall

    home = Home.from_deg(46.07, -29.93, 812.5)
    _, _, connection = sim_udp(home=home, position_s=0.05)
    urls: list[str] = []
    done = threading.Event()
    serving = BackgroundCall(lambda: serve_status_map(
        Connection(connection, heartbeat_s=5.0), on_url=urls.append, until=done.is_set))
    serving.start()
    try:
        end = time.monotonic() + 20
        while not urls and serving.is_alive() and time.monotonic() < end:
            time.sleep(0.05)
        assert urls, serving.error
        port = int(urls[0].rsplit(":", 1)[1].strip("/"))
        assert urls[0] == f"http://127.0.0.1:{port}/"
        code, _, page = _get(port, "/")
        assert code == 200 and b"extra-live" in page
        events = [e for e in _events(port, 12, timeout_s=10) if e[1].get("lat") is not None]
        assert events, "no position streamed"
        last = events[-1][1]
        assert last["lat"] == pytest.approx(46.07, abs=1e-6)
        assert last["lon"] == pytest.approx(-29.93, abs=1e-6)
        assert last["alt_amsl"] == pytest.approx(812.5, abs=0.01)
        assert last["armed"] is False and last["mode"]
    finally:
        done.set()
        serving.join(timeout=10)
    assert not serving.is_alive() and serving.error is None
    with pytest.raises(OSError):  # stopped with it
        _get(port, "/")
