"""``gcs-planner key``: keys made, imported, listed and removed, and their bytes in no
output, neither a line nor --json (issue 26 point 1)."""

from __future__ import annotations

import base64
import hashlib
import io
import json
import stat

import pytest

from gcs_planner.cli import main
from gcs_planner.link.signing_keys import load_key

PASSPHRASE = "mission planner passphrase"


@pytest.fixture(autouse=True)
def _config(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


def _forms(secret: bytes) -> list[str]:
    """Every way the key's bytes could be written out."""
    return [secret.hex(), secret.hex().upper(), base64.b64encode(secret).decode(),
            base64.urlsafe_b64encode(secret).decode().rstrip("="),
            base64.b64encode(secret).decode().rstrip("=")]


def _run(capsys, *argv: str) -> tuple[int, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out + err


def test_key_new_list_import_remove_never_show_the_key_bytes(tmp_path, capsys, monkeypatch):
    outputs = []
    code, text = _run(capsys, "key", "new", "field")
    assert code == 0 and "new key field" in text and "fingerprint" in text
    outputs.append(text)
    code, text = _run(capsys, "key", "new", "spare", "--json")
    outputs.append(text)
    doc = json.loads(text)
    assert code == 0 and doc["name"] == "spare" and len(doc["fingerprint"]) == 8
    monkeypatch.setattr("sys.stdin", io.StringIO(PASSPHRASE + "\n"))
    code, text = _run(capsys, "key", "import", "mp", "--passphrase", "--json")
    assert code == 0 and PASSPHRASE not in text
    outputs.append(text)
    assert load_key("mp").secret == hashlib.sha256(PASSPHRASE.encode()).digest()
    for argv in (["key", "list"], ["key", "list", "--json"], ["--debug", "key", "list"]):
        code, text = _run(capsys, *argv)
        assert code == 0
        outputs.append(text)
    listed = json.loads(outputs[-2])
    assert [k["name"] for k in listed["keys"]] == ["field", "mp", "spare"]
    folder = tmp_path / "config" / "gcs-planner" / "keys"
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    assert {stat.S_IMODE(p.stat().st_mode) for p in folder.iterdir()} == {0o600}
    code, text = _run(capsys, "key", "new", "field")  # refused: the name is taken
    assert code == 2 and "exists already" in text
    outputs.append(text)
    secrets = [load_key(n).secret for n in ("field", "spare", "mp")]
    code, text = _run(capsys, "key", "remove", "spare")
    assert code == 0 and "removed key spare" in text
    outputs.append(text)
    everything = "\n".join(outputs)
    for secret in secrets:
        for form in _forms(secret):
            assert form not in everything


def test_a_passphrase_on_the_command_line_is_refused(capsys):
    with pytest.raises(SystemExit) as ended:
        main(["key", "import", "mp", "--passphrase", "hunter2"])
    assert ended.value.code == 2
    assert "unrecognized arguments" in capsys.readouterr().err


def test_removing_a_missing_key_is_one_line_exit_2(capsys):
    code, text = _run(capsys, "key", "remove", "nothing")
    assert code == 2 and "no key 'nothing'" in text and len(text.strip().splitlines()) == 1


def test_signing_setup_refuses_a_radio_link_without_force_and_sends_nothing(capsys):
    assert _run(capsys, "key", "new", "k")[0] == 0
    code, text = _run(capsys, "signing", "setup", "--connect", "udpin:127.0.0.1:14550",
                      "--key", "k")
    assert code == 2 and "not the vehicle's USB/serial port" in text and "--force" in text


@pytest.mark.parametrize("command", [["upload", "m.waypoints"], ["download", "--out", "d.plan"],
                                     ["clear"], ["status"], ["fence", "clear"]])
def test_every_connecting_command_takes_sign_and_refuses_an_unknown_key(command, tmp_path,
                                                                       capsys):
    from gcs_planner.link.ports import free_udp_port

    (tmp_path / "m.waypoints").write_text("QGC WPL 110\n")
    args = [a if not a.endswith((".waypoints", ".plan")) else str(tmp_path / a)
            for a in command]
    code = main(["--quiet", *args, "--connect", f"udpout:127.0.0.1:{free_udp_port()}",
                 "--sign", "nosuchkey", "--timeout", "0.5"])
    errors = [line for line in capsys.readouterr().err.splitlines()
              if not line.startswith("warning:")]
    assert code == 2 and len(errors) == 1 and "no key 'nosuchkey'" in errors[0]
