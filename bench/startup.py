"""How quickly ``fleet`` answers and a run starts, against a bare Python in the same run.

Times, each as the median of ``--repeats`` fresh processes, in rotating order:

- ``python -c pass``: the floor every command pays;
- ``fleet --help`` and ``fleet run --bogus`` (a bad flag: one line, exit 2);
- time to first step: from the start of ``fleet run --no-record`` (default world,
  kernels cached) to the moment the planner receives its first observation, and the same
  with the recording on.

The children run with Python's default bytecode caching (:data:`ENV`), after one run
that writes the caches.

    python bench/startup.py [--repeats 5]

Prints a table and, last, one JSON line with the medians in seconds and their ratios to
``python -c pass`` (``help_s``, ``bad_flag_s``, ``first_step_s``,
``first_step_recorded_s``, ``pass_s``, ``*_ratio``, and the CPU seconds of the first-step
runs, ``first_step_cpu_s`` and ``first_step_recorded_cpu_s``, which a loaded machine
stretches much less than their wall times).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: Run in the child: the run, stopped at its first observation, printing its wall time.
_FIRST_STEP = """
import sys, time, os
t0 = float(os.environ["STARTUP_T0"])
import fleet.run.observed as observed
real = observed.ObservedPlanner.observe
def observe(self, robot, scan):
    print(f"FIRST_STEP {time.time() - t0:.4f}", flush=True)
    os._exit(0)
observed.ObservedPlanner.observe = observe
from fleet.cli import main
sys.exit(main(sys.argv[1:]))
"""


#: The children's environment: Python's default bytecode caching, as a user's install has
#: (a shell that sets PYTHONDONTWRITEBYTECODE makes every start compile the modules that
#: have no cache yet from source: about 0.3 s more to the first step on this machine).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _fleet() -> str:
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    if exe is None:
        raise SystemExit("no fleet command: pip install -e .")
    return exe


def _wall(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV, check=False)
    return time.perf_counter() - t0


#: CPU seconds (user + system) of the child processes, per case: on a loaded machine the
#: wall times stretch, the CPU a process needs much less.
CPU: dict[str, list[float]] = {}


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _first_step(out: Path, record: bool) -> float:
    argv = [sys.executable, "-c", _FIRST_STEP, "run", "--out", str(out), "-q"]
    if not record:
        argv.append("--no-record")
    env = dict(ENV, STARTUP_T0=repr(time.time()))
    cpu0 = _cpu()
    done = subprocess.run(argv, capture_output=True, text=True, env=env, check=False)
    CPU.setdefault("first_step_recorded_cpu_s" if record else "first_step_cpu_s",
                   []).append(_cpu() - cpu0)
    for line in done.stdout.splitlines():
        if line.startswith("FIRST_STEP "):
            return float(line.split()[1])
    raise SystemExit(f"the run never reached its first step:\n{done.stderr[-2000:]}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    fleet = _fleet()
    out = Path(tempfile.mkdtemp(prefix="startup-"))
    _first_step(out, record=True)  # compiles the kernels (and writes bytecode) if this is the first run
    cases = {
        "pass_s": lambda: _wall([sys.executable, "-c", "pass"]),
        "help_s": lambda: _wall([fleet, "--help"]),
        "bad_flag_s": lambda: _wall([fleet, "run", "--bogus"]),
        "first_step_s": lambda: _first_step(out, record=False),
        "first_step_recorded_s": lambda: _first_step(out, record=True),
    }
    times: dict[str, list[float]] = {k: [] for k in cases}
    names = list(cases)
    for i in range(args.repeats):
        for name in names[i % len(names):] + names[:i % len(names)]:
            times[name].append(cases[name]())
    shutil.rmtree(out, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in times.items()}
    result: dict[str, float] = {k: round(v, 3) for k, v in med.items()}
    print(f"{'what':24s} {'median s':>9s} {'x python -c pass':>17s}   all (s)")
    for k, v in med.items():
        ratio = v / med["pass_s"]
        if k != "pass_s":
            result[k[:-2] + "_ratio"] = round(ratio, 1)
        print(f"{k:24s} {v:9.3f} {ratio:17.1f}   " + " ".join(f"{t:.2f}" for t in times[k]))
    for k, v in CPU.items():
        result[k] = round(statistics.median(v[1:] or v), 3)  # the first may compile
        print(f"{k:24s} {result[k]:9.3f} {'(CPU)':>17s}   " + " ".join(f"{t:.2f}" for t in v))
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
