"""Whether the pybullet GUI can open here (checked before pybullet is asked to)."""

from __future__ import annotations

import os
import socket
import sys


def check_gui() -> None:
    """Raise ``ValueError`` when the pybullet GUI cannot open here.

    On Linux the GUI is an X11 window: when it finds no X server, pybullet's C code prints
    "cannot connect to X server" and ends the whole process, so the check comes first:
    ``DISPLAY`` must be set and its server must take a connection (the local socket of
    ``:N``, or TCP port 6000 + N of ``host:N``). A server that refuses the client later
    (its authorisation) is not caught here.
    """
    if not sys.platform.startswith("linux"):
        return
    display = os.environ.get("DISPLAY", "")
    if not display:
        raise ValueError("the pybullet GUI needs an X display and DISPLAY is not set "
                         "(run headless without --gui, or under xvfb-run)")
    reason = _x_server_unreachable(display)
    if reason:
        raise ValueError(f"the pybullet GUI cannot open: DISPLAY={display!r} {reason} "
                         "(run headless without --gui, or under xvfb-run)")


def _x_server_unreachable(display: str) -> str:
    """Why the X server of ``display`` (``[host]:N[.screen]``) takes no connection, or ""."""
    host, sep, rest = display.rpartition(":")
    number = rest.split(".", 1)[0]
    if not sep or not number.isdigit():
        return "is not of the form [host]:N"
    if host in ("", "unix"):
        path = f"/tmp/.X11-unix/X{number}"
        for address in (path, "\0" + path):  # the file socket, then Linux's abstract one
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
                try:
                    sock.connect(address)
                    return ""
                except OSError:
                    continue
        return f"has no X server listening ({path})"
    try:
        with socket.create_connection((host, 6000 + int(number)), timeout=2.0):
            return ""
    except OSError as exc:
        return f"has no X server that answers on {host}:{6000 + int(number)} ({exc.strerror or exc})"
