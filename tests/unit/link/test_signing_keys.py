"""Signing keys on disk (0600 files in a 0700 folder, never shown) and the signing timestamp
that never goes backwards across runs (issue 26 points 1 and 2)."""

from __future__ import annotations

import hashlib
import socket
import stat

import pytest

from gcs_planner.errors import InputError
from gcs_planner.link import VehicleLink
from gcs_planner.link.signing import LinkSigning
from gcs_planner.link.signing_keys import (
    SIGNING_EPOCH_S,
    import_key,
    initial_timestamp,
    keys_folder,
    list_keys,
    load_key,
    new_key,
    passphrase_key,
    remove_key,
    save_timestamp,
    timestamp_now,
    timestamp_path,
)


@pytest.fixture(autouse=True)
def _config(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


def _mode(path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_new_key_is_a_0600_file_in_a_0700_folder_under_xdg_config_home(tmp_path):
    info = new_key("field")
    assert info.path == tmp_path / "config" / "gcs-planner" / "keys" / "field.key"
    assert _mode(info.path) == 0o600
    assert _mode(keys_folder()) == 0o700
    key = load_key("field")
    assert len(key.secret) == 32 and info.fingerprint == key.fingerprint
    assert info.fingerprint == hashlib.sha256(key.secret).hexdigest()[:8]
    assert key.secret.hex() not in repr(key) and key.secret.hex() not in repr(info)


def test_a_wider_existing_folder_is_narrowed_to_0700(tmp_path):
    folder = tmp_path / "config" / "gcs-planner" / "keys"
    folder.mkdir(parents=True, mode=0o755)
    folder.chmod(0o755)
    new_key("a")
    assert _mode(folder) == 0o700


def test_two_new_keys_differ_and_a_taken_name_is_refused_without_overwriting():
    first = new_key("a")
    second = new_key("b")
    assert load_key("a").secret != load_key("b").secret
    assert first.fingerprint != second.fingerprint
    with pytest.raises(InputError, match="key 'a' exists already"):
        new_key("a")
    assert load_key("a").fingerprint == first.fingerprint


def test_a_key_readable_by_others_is_refused():
    info = new_key("open")
    info.path.chmod(0o644)
    with pytest.raises(InputError, match=r"may be read by others \(mode 0644\)"):
        load_key("open")


@pytest.mark.parametrize("name", ["", "../x", "a/b", ".hidden", "x" * 65, "sp ace"])
def test_bad_key_names_are_refused_naming_the_field(name):
    with pytest.raises(InputError, match="field 'name'"):
        new_key(name)


def test_list_shows_name_created_and_fingerprint_and_remove_deletes():
    a, b = new_key("b-key"), new_key("a-key")
    listed = list_keys()
    assert [k.name for k in listed] == ["a-key", "b-key"]
    assert [k.fingerprint for k in listed] == [b.fingerprint, a.fingerprint]
    remove_key("a-key")
    assert [k.name for k in list_keys()] == ["b-key"]
    with pytest.raises(InputError, match="no key 'a-key'"):
        remove_key("a-key")
    with pytest.raises(InputError, match="no key 'a-key'"):
        load_key("a-key")


def test_the_passphrase_key_is_sha256_of_its_ascii_bytes_as_mavproxy_derives_it():
    assert passphrase_key("correct horse") == hashlib.sha256(b"correct horse").digest()
    info = import_key("mp", passphrase_key("correct horse"))
    assert load_key("mp").secret == hashlib.sha256(b"correct horse").digest()
    assert info.fingerprint == hashlib.sha256(load_key("mp").secret).hexdigest()[:8]
    with pytest.raises(InputError, match="must be ASCII"):
        passphrase_key("grüße")
    with pytest.raises(InputError, match="empty"):
        passphrase_key("")


def test_timestamps_count_10_us_since_2015():
    assert timestamp_now(SIGNING_EPOCH_S) == 0
    assert timestamp_now(SIGNING_EPOCH_S + 1.5) == 150_000
    assert timestamp_now(0) == 0


def test_the_saved_timestamp_wins_over_a_clock_set_back(tmp_path):
    assert timestamp_path().name == "signing-timestamp"
    now = SIGNING_EPOCH_S + 1000.0
    assert initial_timestamp(now) == 100_000_000  # nothing saved yet
    save_timestamp(200_000_000)
    assert initial_timestamp(now) == 200_000_001  # the clock is behind the last run
    save_timestamp(150_000_000)  # never lowered
    assert initial_timestamp(now) == 200_000_001
    assert initial_timestamp(SIGNING_EPOCH_S + 5000.0) == 500_000_000


def _signed_run(key_name: str) -> tuple[list[int], int, int]:
    """One run: a signed link opened, sending heartbeats to a socket, closed; the signing
    timestamps of the packets it sent, the one it saved, and its link id."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        port = rx.getsockname()[1]
        with VehicleLink.open(f"udpout:127.0.0.1:{port}",
                              signing=LinkSigning(load_key(key_name))) as link:
            packets = [rx.recv(300), rx.recv(300)]  # two heartbeats, 1 s apart
            link_id = link.conn.mav.signing.link_id
    assert all(p[2] & 1 for p in packets)  # incompat flag: signed
    stamps = [int.from_bytes(p[-12:-6], "little") for p in packets]
    assert all(p[-13] == link_id for p in packets)
    return stamps, int(timestamp_path().read_text()), link_id


def test_two_runs_in_a_row_sign_with_increasing_timestamps_and_link_ids():
    new_key("k")
    first, first_saved, first_id = _signed_run("k")
    assert first[1] > first[0] and first_saved >= first[1]
    second, second_saved, second_id = _signed_run("k")
    assert second[0] > first_saved and second_saved >= second[1] > second[0]
    assert first_id != second_id and 1 <= first_id <= 255
