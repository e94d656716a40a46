"""Time of one settlement iteration, and of a whole life.

Preset ``settle-transition`` (the example coach at 160 km/h over 300 m of soft-to-stiff
formation, a 90 m window, 5e-4 s): times one iteration of ``railvti.settle`` (the passage,
the loads, the train count, the static state and the longitudinal level) on the track as
built and on the track after ``--iterations`` iterations of the loop (hanging sleepers at
the transition and at the stretch's ends: their voids are stepped unilateral), and prints
the median and least over ``--repeats``, beside the target of issue 21 (about 1 s an
iteration, a 50-iteration life in about a minute).  Then runs the whole loop of the preset
to ``--iterations`` and prints its wall time per iteration.

    python3 benchmarks/bench_settle.py [--repeats 5] [--iterations 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import railvti
from railvti import settlement as S
from railvti.presets import preset_path

TARGET = 1.0  # s an iteration


def one_iteration(sc, sleepers, gaps, x_level, law):
    loads, model = S.settlement_loads(sc, sleepers, gaps)
    state = S.State(1, gaps.copy(), np.zeros((sleepers.size, 0)), np.zeros((sleepers.size, 0)),
                    np.zeros((sleepers.size, len(law.layers))))
    state.advance(loads, S.trains_for(state, loads, law, first=False), law)
    S.static_state(sc, sleepers, state.settlement, x_level)
    return model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--iterations", type=int, default=20)
    args = ap.parse_args()
    sc = railvti.load_scenario(preset_path("settle-transition"))
    law = sc.settlement
    sleepers = S.settling_sleepers(sc)
    x_level = S._level_x(sc, sleepers)
    t0 = time.perf_counter()
    life = S.settle(sc.replace(settlement=law.replace(max_iterations=args.iterations)), message=lambda t: None)
    wall = time.perf_counter() - t0
    settled = life.settlement.values[-1]
    for name, gaps in (("as built", np.zeros(sleepers.size)), (f"after {args.iterations} iterations", settled)):
        one_iteration(sc, sleepers, gaps, x_level, law)  # compiled, cached
        times = []
        for _ in range(args.repeats):
            t1 = time.perf_counter()
            model = one_iteration(sc, sleepers, gaps, x_level, law)
            times.append(time.perf_counter() - t1)
        print(f"one iteration, {name}: median {statistics.median(times):.2f} s, least {min(times):.2f} s "
              f"({model.n_steps:,} steps, {model.voids.size} voids stepped unilateral of {sleepers.size} settling "
              f"sleepers; target about {TARGET:g} s)")
    print(f"the loop, {life.sizes['iteration']} iterations to {float(life.tonnage[-1]):.3g} MGT: {wall:.1f} s, "
          f"{wall / life.sizes['iteration']:.2f} s an iteration (the first compiles or loads the kernel)")


if __name__ == "__main__":
    main()
