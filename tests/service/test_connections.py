"""Connections that never finish a request are closed (issue #23: uvicorn kept 50 half-open
connections for 60 s). Reference: the kernel's view of each socket (EOF from the server)."""

from __future__ import annotations

import http.client
import socket
import time

from conftest import wait_until


def _closed_by_server(sock: socket.socket) -> bool:
    try:
        return sock.recv(1024) == b""
    except (BlockingIOError, TimeoutError):
        return False
    except ConnectionResetError:
        return True


def test_half_open_connections_are_closed_and_the_service_answers(sqlite_backend, procs):
    url = procs.api(sqlite_backend, header_timeout_s=1.0)
    host, port = url.removeprefix("http://").split(":")
    idle = [socket.create_connection((host, int(port)), timeout=5) for _ in range(25)]
    partial = [socket.create_connection((host, int(port)), timeout=5) for _ in range(25)]
    for sock in partial:
        sock.sendall(b"GET /jobs HTTP/1.1\r\nHo")  # a head that never ends
    for sock in idle + partial:
        sock.setblocking(False)
    # a client that does finish its requests, on one keep-alive connection, is unaffected
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    for _ in range(3):
        conn.request("GET", "/jobs")
        assert conn.getresponse().read()
        time.sleep(0.4)  # well inside the deadline, which restarts after each response
    conn.close()
    wait_until(
        lambda: all(_closed_by_server(s) for s in idle + partial),
        30,
        "the server to close every connection that sent no complete request head",
    )
    for sock in idle + partial:
        sock.close()
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("GET", "/health")
    assert conn.getresponse().status == 200
