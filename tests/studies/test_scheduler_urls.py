"""--scheduler takes tcp://HOST:PORT only; anything else, or a port that is not a scheduler,
is refused with one line (exit 2) within 5 s, and no client is left behind.
"""

from __future__ import annotations

import importlib.util
import socket
import threading
import time

import pytest
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.errors import SourceseekError
from sourceseek.studies.cluster import connect, scheduler_address


def test_a_tcp_address_is_split_into_host_and_port():
    assert scheduler_address("tcp://127.0.0.1:8786") == ("127.0.0.1", 8786)
    assert scheduler_address("tcp://scheduler.lan:8786/") == ("scheduler.lan", 8786)


@pytest.mark.parametrize(
    ("address", "needle"),
    [
        ("tcp://", "not a scheduler address"),
        ("tcp://127.0.0.1", "not a scheduler address"),
        ("tcp://127.0.0.1:0", "not a scheduler address"),
        ("tcp://127.0.0.1:99999", "not a scheduler address"),
        ("tcp://127.0.0.1:port", "not a scheduler address"),
        ("http://127.0.0.1:8786", "the http:// protocol is not supported"),
        ("inproc://x", "the inproc:// protocol is not supported"),
        ("ucx://127.0.0.1:8786", "the ucx:// protocol is not supported"),
        ("tls://127.0.0.1:8786", "the tls:// protocol is not supported"),
        ("127.0.0.1:8786", "give tcp://HOST:PORT"),
        ("tcp://127.0.0.1:8786/status?x=1", "tcp://HOST:PORT and nothing more"),
        ("tcp://user@127.0.0.1:8786", "tcp://HOST:PORT and nothing more"),
    ],
)
def test_every_other_address_is_refused_naming_the_form(address, needle):
    started = time.monotonic()
    with pytest.raises(SourceseekError, match=needle.replace("?", r"\?")):
        connect(address)
    assert time.monotonic() - started < 1


def _talker(payload: bytes) -> tuple[socket.socket, threading.Thread]:
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def serve() -> None:
        for _ in range(3):  # the probe, and any retry
            try:
                conn, _ = server.accept()
            except OSError:
                return
            with conn:
                conn.sendall(payload)
                time.sleep(0.2)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    return server, thread


@pytest.mark.skipif(importlib.util.find_spec("distributed") is None, reason="needs [dask]")
@pytest.mark.parametrize("payload", [b"\xff" * 64, b"HTTP/1.1 400 Bad Request\r\n\r\n", b"x"])
def test_a_port_that_speaks_but_not_as_a_scheduler_is_refused_at_once(payload):
    server, _ = _talker(payload)
    with server:
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        started = time.monotonic()
        with pytest.raises(SourceseekError, match="not as a dask scheduler|not a dask scheduler"):
            connect(address)
        assert time.monotonic() - started < 5


@pytest.mark.parametrize("address", ["inproc://x", "tcp://", "http://127.0.0.1:1/"])
def test_the_command_line_says_it_in_one_line(address, tmp_path):
    res = CliRunner().invoke(
        app, ["compare", "paper-sim", "--runs", "2", "--no-plot", "--scheduler", address]
    )
    assert res.exit_code == 2
    text = " ".join(res.output.split())  # (the terminal wraps the one message)
    assert text.startswith("error: --scheduler") and text.count("error:") == 1, res.output
    assert "tcp://HOST:PORT" in text and "Traceback" not in text
