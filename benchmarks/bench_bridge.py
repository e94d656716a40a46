"""Bridges on a long line: the moving window carrying a deck.

Runs preset ``bridge-crossing`` (the example coach over a 25.2 m deck, German low 1-120 m,
dt = 0.5 ms, 300 km/h) on a line of ``--km`` kilometres with the deck at its middle, with
the auto window, and the same line without the deck; prints steps, DOFs, wall time, time
per step and the window's rebuilds for each.  While the window holds a node of the deck it
has the decks' places at every node (9 DOFs a bay instead of 6: docs/model.md s.4.2) and
is rebuilt each bay (by the stepping loop itself); elsewhere it is plain track.

``--viaduct N`` puts N such spans on shared supports instead (a viaduct of simply supported
spans) and also runs that line whole (``track.window = "none"``, what such decks needed
before the window could carry them), for the time per step of both.

    python3 benchmarks/bench_bridge.py [--km 5] [--repeat 2] [--viaduct N]
"""

from __future__ import annotations

import argparse
import time

import railvti
from railvti.presets import preset_path


def scenario(km: float, deck: bool, spans: int = 1, window: str = "auto") -> railvti.Scenario:
    d = railvti.load_scenario(preset_path("bridge-crossing")).to_dict()
    ls = d["track"]["sleeper_spacing"]
    length = round(km * 1000.0 / ls) * ls
    mid = round(length / 2 / ls) * ls
    d["track"]["length"] = length
    d["run"].update(start=120.0, end=length - 60.0)
    if deck:
        b = d["track"]["bridges"][0]
        d["track"]["bridges"] = [dict(b, start=mid + i * b["span"]) for i in range(spans)]
        d["output"]["bridge_points"] = [mid + b["span"] / 2]
    else:
        d["track"].pop("bridges")
        d["output"].pop("bridge_points")
    d["output"]["rail_points"] = [mid + 12.9]
    d["output"]["every"] = 10
    d["track"]["window"] = window
    return railvti.scenario_from_dict(d)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--km", type=float, default=5.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--viaduct", type=int, default=0, metavar="N", help="N spans on shared supports")
    args = parser.parse_args()
    print(f"{'line':>12s} {'steps':>8s} {'DOFs':>6s} {'wall s':>7s} {'us/step':>8s} {'rebuilds':>8s}  deck")
    runs = [(False, 1, "auto"), (True, 1, "auto")]
    if args.viaduct:
        runs = [(False, 1, "auto"), (True, args.viaduct, "auto"), (True, args.viaduct, "none")]
    railvti.simulate(scenario(0.6, True, 2 if args.viaduct else 1, "none").with_key("run.end", 130.0))  # compile
    for deck, spans, window in runs:
        sc = scenario(args.km, deck, spans, window)
        best = None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            ds = railvti.simulate(sc)
            wall = time.perf_counter() - t0
            best = wall if best is None else min(best, wall)
        deck_text = (f"{spans} span{'s' if spans > 1 else ''}, window {window}: max |a| "
                     f"{float(ds.max_abs_bridge_acceleration[0]):.3f} m/s^2, DAF {float(ds.bridge_daf[0]):.3f}"
                     if deck else "none")
        print(f"{args.km:9.1f} km {sc.run.n_steps:8d} {ds.attrs['degrees_of_freedom']:6d} {best:7.2f} "
              f"{1e6 * best / sc.run.n_steps:8.1f} {ds.attrs['track_refactorisations']:8d}  {deck_text}")


if __name__ == "__main__":
    main()
