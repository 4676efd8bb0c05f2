#!/usr/bin/env python3
"""The soak: build/sim/vgfc holds the simulated cell for one simulated hour (lockstep, as fast as
the machine goes) with an operator at the console: a command every --console-every-s simulated
seconds (the scene's console_script, which does not pace the run to the wall clock), cycling
through the read-only commands, a parameter set and a refused one. Meanwhile this script samples
the process' resident memory and open descriptors from /proc; then a draw mission on the same
binary. It checks that every console line got its reply, that the RSS and the descriptor count
stay flat after the first tenth of the run, that nothing was allocated after the heap seal and
that no deadline was missed, and prints the numbers docs/results.md quotes.

    python3 tests/soak/soak.py [--hold-s 3600] [--console-every-s 10] [--out DIR]   (make soak)
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

SIM = "build/sim/vgfc"
# What the operator types, in turn (docs/console.md); the last one is refused (XMIN above XMAX).
CONSOLE_LINES = ["status", "joints", "wrench", "perf", "param get SAFE_FORCE_MAX", "features", "plane",
                 "param set SAFE_FORCE_MAX 55", "param list", "version", "help", "param set SAFE_WS_XMIN 9"]


def sample(pid):
    """(rss_kib, open fds) of pid, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            rss = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
        return rss, len(os.listdir(f"/proc/{pid}/fd"))
    except (OSError, StopIteration):
        return None


def run(sim, args, out_dir, stdout_path=None):
    """Runs the binary, sampling it every 0.2 s; returns (exit code, samples, summary, seconds)."""
    start = time.monotonic()
    stdout = open(stdout_path, "w") if stdout_path else subprocess.DEVNULL
    p = subprocess.Popen([sim] + args + ["--out", out_dir, "--quiet"], stdout=stdout, stderr=subprocess.PIPE,
                         text=True)
    samples = []
    while p.poll() is None:
        s = sample(p.pid)
        if s:
            samples.append((time.monotonic() - start, s[0], s[1]))
        time.sleep(0.2)
    err = p.stderr.read()
    if stdout_path:
        stdout.close()
    seconds = time.monotonic() - start
    summary = {}
    path = os.path.join(out_dir, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            summary = json.load(f)
    if p.returncode != 0:
        print(err, file=sys.stderr)
    return p.returncode, samples, summary, seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hold-s", type=float, default=3600.0, help="simulated seconds of the hold")
    ap.add_argument("--console-every-s", type=float, default=10.0, help="simulated seconds between console lines")
    ap.add_argument("--sim", default=SIM, help="the firmware to soak (default build/sim/vgfc)")
    ap.add_argument("--out", help="keep the runs here (default: a temporary directory, removed)")
    a = ap.parse_args()
    base = a.out or tempfile.mkdtemp(prefix="vgfc-soak-")
    failures = []
    try:
        os.makedirs(base, exist_ok=True)
        # The operator: a line every console_every_s from the first one to the end of the hold.
        n_lines = int(a.hold_s / a.console_every_s) - 1
        script = [{"t_s": round((i + 1) * a.console_every_s, 6), "line": CONSOLE_LINES[i % len(CONSOLE_LINES)]}
                  for i in range(max(n_lines, 0))]
        scene = os.path.join(base, "console_scene.json")
        with open(scene, "w") as f:
            json.dump({"console_script": script}, f)
        replies_path = os.path.join(base, "console_replies.txt")
        # One telemetry row every 25 ticks (10 Hz): an hour is 36,000 rows, not 900,000.
        code, samples, s, secs = run(a.sim, ["--mission", "hold", "--scene", scene, "--param", f"MIS_HOLD_S={a.hold_s}",
                                      "--param", "TLM_DECIMATE=25"], os.path.join(base, "hold"), replies_path)
        if code != 0:
            failures.append(f"hold: exit {code}")
        with open(replies_path) as f:
            replies = [line.rstrip("\r\n") for line in f]
        ok = sum(1 for r in replies if r == "ok")
        errors = sum(1 for r in replies if r.startswith("error: "))
        refused = sum(1 for x in script if x["line"] == CONSOLE_LINES[-1])
        print(f"console: {len(script)} lines typed every {a.console_every_s:g} s simulated, {ok} ok, {errors} errors "
              f"({refused} expected), {len(replies)} reply lines")
        if ok + errors != len(script) or errors != refused:
            failures.append(f"console: {len(script)} lines, {ok} ok and {errors} error replies")
        # Flat: from the first tenth of the run (warm-up: the files' buffers, the first pages) to
        # the last tenth (the end writes its reports and the summary).
        settled = [x for x in samples if secs * 0.1 <= x[0] <= secs * 0.9]
        if len(settled) < 5:
            failures.append(f"hold: only {len(settled)} samples after warm-up (run too short to judge)")
        else:
            rss = [x[1] for x in settled]
            fds = [x[2] for x in settled]
            growth = rss[-1] - rss[0]
            print(f"hold {a.hold_s:.0f} s simulated in {secs:.1f} s wall: {len(samples)} samples; "
                  f"RSS {rss[0]} -> {rss[-1]} KiB (min {min(rss)}, max {max(rss)}), growth {growth} KiB; "
                  f"fds {min(fds)}..{max(fds)}")
            if max(rss) - min(rss) > 1024:
                failures.append(f"hold: RSS moved by {max(rss) - min(rss)} KiB after warm-up")
            if max(fds) != min(fds):
                failures.append(f"hold: open descriptors went from {min(fds)} to {max(fds)}")
        loop = s.get("loop", {})
        print(f"hold summary: ok {s.get('ok')}, ticks {loop.get('ticks')}, sim_time_s {s.get('sim_time_s')}, "
              f"heap_allocs_after_seal {loop.get('heap_allocs_after_seal')}, deadline_misses "
              f"{loop.get('deadline_misses')}, telemetry_rows {loop.get('telemetry_rows')}, "
              f"tick_mean_us {loop.get('tick_mean_us')}, tick_wcet_us {loop.get('tick_wcet_us')}")
        if s.get("ok") is not True or loop.get("heap_allocs_after_seal") != 0 or loop.get("deadline_misses") != 0:
            failures.append("hold: summary not clean")

        code, samples, s, secs = run(a.sim, ["--mission", "draw", "--calib", "tests/scenes/calib_thesis.json", "--trap-fp"],
                                     os.path.join(base, "draw"))
        loop = s.get("loop", {})
        print(f"draw: exit {code} in {secs:.1f} s wall, sim_time_s {s.get('sim_time_s')}, heap_allocs_after_seal "
              f"{loop.get('heap_allocs_after_seal')}, deadline_misses {loop.get('deadline_misses')}, "
              f"peak RSS {max((x[1] for x in samples), default=0)} KiB")
        if code != 0 or loop.get("heap_allocs_after_seal") != 0 or loop.get("deadline_misses") != 0:
            failures.append(f"draw: exit {code}, summary not clean")
    finally:
        if not a.out:
            shutil.rmtree(base, ignore_errors=True)
    for f in failures:
        print("soak: FAIL " + f, file=sys.stderr)
    print("soak: " + ("FAILED" if failures else "ok"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
