"""``fleet vehicles`` and ``fleet station`` in separate processes: kernels compiled before the
vehicles announce themselves, and a vehicles process that falls silent is lost, then
rejoins and gets work."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _fleet() -> str:
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    assert exe is not None
    return exe


def test_every_sim_kernel_is_compiled_before_the_first_heartbeat():
    """In a fresh process (nothing compiled or loaded yet), at the vehicles' first update
    the kernels of the vehicles' loop already have a compiled signature, and none gets one
    later in the loop (compiled there, they kept the vehicles silent for seconds on a loaded
    machine). (A noise-free lidar never calls the noise draw: only the signatures the loop
    adds count, not the kernels it leaves alone.)"""
    script = textwrap.dedent("""
        import json, socket
        import numba
        import sim.beam_kernels, sim.safety_kernel
        from fleet.config import RunConfig
        from fleet.run import remote
        from fleet.vehicle import Vehicle

        mods = [m for name, m in sorted(__import__("sys").modules.items())
                if name.startswith("sim.") and m is not None]
        kernels = {f"{m.__name__}.{n}": k for m in mods for n, k in vars(m).items()
                   if isinstance(k, numba.core.registry.CPUDispatcher)}
        seen, updates = {}, []
        update = Vehicle.update
        def counted(self, t):
            if not seen:
                seen.update({n: len(k.signatures) for n, k in kernels.items()})
            updates.append(t)
            update(self, t)
        Vehicle.update = counted
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        remote.serve_vehicles(RunConfig(world="fig1", robots=1, motion="physics"),
                              f"udpout:127.0.0.1:{s.getsockname()[1]}", speed=50.0,
                              should_stop=lambda: len(updates) >= 45)  # 1.5 s: 15 scans
        later = {n: len(k.signatures) for n, k in kernels.items()}
        print(json.dumps({"first": seen, "later": later}))
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).resolve().parents[2])
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.strip().splitlines()[-1])
    first, later = got["first"], got["later"]
    assert len(first) >= 5
    for name in ("sim.safety_kernel.gap_ahead", "sim.safety_kernel.near_returns",
                 "sim.beam_kernels.ray_segments", "sim.beam_kernels.measured_ranges"):
        assert first[name] >= 1, (name, first)
    assert later == first  # nothing compiled inside the loop


def test_a_vehicles_process_that_falls_silent_is_lost_then_rejoins_and_gets_work(tmp_path):
    port = _free_udp_port()
    station = subprocess.Popen(
        [_fleet(), "station", "--connect", f"udpin:127.0.0.1:{port}", "--world", "fig1",
         "--robots", "1", "--out", str(tmp_path), "--run-id", "st", "--no-record",
         "--max-steps", "4", "--max-sim-time", "120", "--lost-timeout", "2",
         "--no-robots-timeout", "30"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    vehicles = subprocess.Popen(
        [_fleet(), "vehicles", "--world", "fig1", "--robots", "1", "--motion", "teleport",
         "--serve", f"udpout:127.0.0.1:{port}", "--linger", "2", "--max-sim-time", "120"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The station says on stderr who answered: the vehicles are stopped the moment it has
    # heard them (a whole run of fig1 now takes a second or two, too short to wait for more).
    err_lines: list[str] = []
    heard = threading.Event()

    def read_stderr() -> None:
        for line in station.stderr:
            err_lines.append(line)
            if "answered" in line:
                heard.set()

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    try:
        assert heard.wait(timeout=90), "the station never heard the vehicles"
        vehicles.send_signal(signal.SIGSTOP)  # a machine too busy to run them, for 4 s
        time.sleep(4.0)
        vehicles.send_signal(signal.SIGCONT)
        station.wait(timeout=120)
        reader.join(timeout=10)
        s_err = "".join(err_lines)
        vehicles.communicate(timeout=120)
    finally:
        for proc in (station, vehicles):
            if proc.poll() is None:
                proc.send_signal(signal.SIGCONT)
                proc.kill()
                proc.wait(timeout=10)
    summary = json.loads((tmp_path / "st" / "summary.json").read_text())
    texts = [e["text"] for e in summary["events"]]
    lost = [i for i, t in enumerate(texts) if t.startswith("robot 0: lost")]
    back = [i for i, t in enumerate(texts) if t.startswith("robot 0: rejoined")]
    assert lost and back and lost[0] < back[0], texts
    assert summary["ended"] == "step_cap", (summary["ended"], s_err)
    assert summary["link"]["station"]["rejoins"] == 1
    assert summary["steps"]["per_robot"] == [4]  # work went on after it came back
