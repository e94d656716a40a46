"""The first run on a fresh machine: ``railvti run --preset example`` with an empty
compilation cache against the same run with the cache filled.

Each round makes a new, empty numba cache folder (``NUMBA_CACHE_DIR``), runs the command
twice in processes of their own (the first compiles the stepping kernel and fills the
cache, the second loads it) and prints both wall times and their difference; the medians
over ``--rounds`` come last.

    python3 benchmarks/bench_first_run.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(cmd: list[str], env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return wall, proc.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    cold, warm = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "example.nc")
        cmd = [sys.executable, "-m", "railvti.cli", "run", "--preset", "example", "-o", out, "--quiet"]
        for i in range(args.rounds):
            env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / f"cache-{i}"))
            c, said = timed(cmd, env)
            w, _ = timed(cmd, env)
            cold.append(c)
            warm.append(w)
            notice = "said it compiles" if "compiling the stepping kernel" in said else "said nothing"
            print(f"round {i + 1}: empty cache {c:5.1f} s ({notice}), filled cache {w:5.1f} s, difference {c - w:5.1f} s")
    c, w = statistics.median(cold), statistics.median(warm)
    print(f"median: empty cache {c:.1f} s, filled cache {w:.1f} s, the first run's extra {c - w:.1f} s")


if __name__ == "__main__":
    main()
