"""Machine stall probe for the node benchmark (cyclictest in miniature).

Sleeps 1 ms in a loop and records every wake-up that comes more than
``--threshold-ms`` late (wall clock, CLOCK_MONOTONIC). Run beside the node at the
same scheduling (``--priority``): a stall it sees is time the machine did not run
a ready thread of that priority (hypervisor steal, kernel work, a higher-priority
task) -- not the node's code. On SIGINT/SIGTERM it prints one JSON line:
``{"wakeups": n, "late": [[t_monotonic_s, lateness_ms], ...], "scheduling": "..."}``.

    python bench/stall_probe.py --priority 10      # until SIGINT (bench_node.py starts and stops it)
"""
import argparse
import json
import os
import signal
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority (0 = normal scheduling)")
    ap.add_argument("--threshold-ms", type=float, default=2.0, help="record wake-ups later than this")
    ap.add_argument("--period-ms", type=float, default=1.0)
    args = ap.parse_args(argv)
    sched = "SCHED_OTHER"
    if args.priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.priority))
            sched = f"SCHED_FIFO {args.priority}"
        except OSError as exc:
            sched = f"SCHED_OTHER (FIFO refused: {exc.strerror})"
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    period = args.period_ms * 1e-3
    threshold = args.threshold_ms * 1e-3
    late = []
    n = 0
    last = time.monotonic()
    while not stop:
        time.sleep(period)
        now = time.monotonic()
        n += 1
        lateness = now - last - period
        if lateness > threshold:
            late.append([round(last, 6), round(lateness * 1e3, 3)])
        last = now
    print(json.dumps({"wakeups": n, "late": late, "scheduling": sched}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
