"""How long the long make targets took: ``results/durations.csv``, written by the targets themselves.

``make design`` and ``make reproduce`` call ``python -m openev.durations start <target>`` first and
``python -m openev.durations stop <target>`` last; the record holds the wall time, whether the run
cache was empty at the start (``cold``: every closed-loop run computed) and the machine (CPU model,
cores).  A target that fails leaves the record alone.  The README states no duration of its own:
it points here (``tests/unit/test_readme.py``), so the numbers a newcomer reads are measured ones.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from . import paths

RECORD = paths.RESULTS / "durations.csv"
FIELDS = ("target", "minutes", "cold", "cpu", "cores", "date")


def _stamp(target: str) -> Path:
    return paths.cache() / "durations" / f"{target}.json"


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), or the platform's processor string."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return " ".join(line.split(":", 1)[1].split())
    except OSError:
        pass
    return platform.processor() or "unknown"


def start(target: str) -> Path:
    """Note the start of ``target`` and whether the run cache is empty."""
    runs = paths.cache() / "runs"
    cold = not (runs.is_dir() and any(runs.iterdir()))
    path = _stamp(target)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"t0": time.time(), "cold": cold}))
    return path


def stop(target: str, now: float | None = None) -> dict:
    """Write ``target``'s row of :data:`RECORD` (replacing its earlier one) from the start noted by :func:`start`."""
    path = _stamp(target)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no start noted for {target!r} (python -m openev.durations start {target})")
    s = json.loads(path.read_text())
    row = {"target": target, "minutes": f"{((now or time.time()) - s['t0']) / 60:.1f}", "cold": str(bool(s["cold"])),
           "cpu": cpu_model(), "cores": str(os.cpu_count() or 1),
           "date": datetime.now(timezone.utc).strftime("%Y-%m-%d")}
    rows = [r for r in read() if r["target"] != target] + [row]
    RECORD.parent.mkdir(parents=True, exist_ok=True)
    with open(RECORD, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(sorted(rows, key=lambda r: r["target"]))
    path.unlink()
    return row


def read() -> list[dict]:
    """The rows of :data:`RECORD` (none if it does not exist yet)."""
    if not RECORD.is_file():
        return []
    with open(RECORD, newline="") as fh:
        return list(csv.DictReader(fh))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] not in ("start", "stop"):
        print("usage: python -m openev.durations start|stop TARGET", file=sys.stderr)
        return 2
    if argv[0] == "start":
        start(argv[1])
    else:
        r = stop(argv[1])
        print(f"{r['target']}: {r['minutes']} min ({'cold' if r['cold'] == 'True' else 'warm'} run cache, {r['cores']} "
              f"cores, {r['cpu']}) -> {RECORD.relative_to(paths.ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
