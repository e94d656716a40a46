"""The bridge study (preset ``bridge-crossing``, ``examples/bridge_crossing.py``): one coach and
a train of four over a 25.2 m deck, against the resonance of equally spaced loads."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

from railvti import load_scenario
from railvti.presets import preset_path
from railvti.track import deck_frequencies

EXAMPLES = Path(__file__).parent.parent / "examples"


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("bridge")
    done = subprocess.run([sys.executable, str(EXAMPLES / "bridge_crossing.py"), "--quick", "-o", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (out / "bridge_crossing.png").stat().st_size > 10_000
    with open(out / "bridge_crossing.csv") as fh:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def test_the_preset_deck_is_the_documented_one():
    sc = load_scenario(preset_path("bridge-crossing"))
    tr, br = sc.track, sc.track.bridges[0]
    # the bare deck: a pinned-pinned Euler-Bernoulli beam, f1 = (pi/L)^2 sqrt(EI/m) / (2 pi)
    # (4.49 Hz for the preset's 25.2 m, 3.3e10 N m^2, 10 t/m)
    bare = (math.pi / br.span) ** 2 * math.sqrt(br.bending_stiffness / br.mass_per_length) / (2 * math.pi)
    assert br.frequency_hz() == pytest.approx(bare, rel=1e-12)
    assert round(bare, 2) == 4.49  # the figure the preset's header and docs/studies.md quote
    # with the track on it: the same beam with the rail's EI added and the track's mass per
    # metre (rail, and a half-sleeper and its ballast every sleeper spacing) lumped on it, 4.25 Hz.
    # The closed form leaves out the rail and ballast shear continuing over the supports into
    # the approaches, which stiffen the mode a little, and the pads and ballast between deck
    # and sleepers (a sleeper on its pad and ballast springs: above 80 Hz, far above): 0.2 % allowed
    track_mass = tr.rail_mass + (tr.sleeper_mass + tr.ballast_mass) / tr.sleeper_spacing
    loaded = (math.pi / br.span) ** 2 * math.sqrt((br.bending_stiffness + tr.rail_bending_stiffness)
                                                  / (br.mass_per_length + track_mass)) / (2 * math.pi)
    f1 = float(deck_frequencies(tr)[0][0])
    assert f1 == pytest.approx(loaded, rel=2e-3)


def test_four_coaches_build_up_the_resonance_one_coach_does_not(rows):
    """Equally spaced axle groups (25 m apart) drive the deck in phase at v = f1 d / k: near
    k = 1 (383 km/h) four coaches add their free vibrations, so the deck accelerates much more
    than under one coach; away from it (260 km/h, between k = 1 and k = 2) they barely add."""
    by = {(int(r["coaches"]), int(r["speed_kmh"])): r for r in rows}
    acc = {k: r["max_abs_deck_acceleration_m_s2"] for k, r in by.items()}
    assert acc[(4, 400)] / acc[(1, 400)] > 1.5
    assert acc[(4, 260)] / acc[(1, 260)] < 1.3
    assert by[(4, 400)]["daf"] > by[(4, 260)]["daf"] > 1.0
    for r in rows:
        # the deck does not change the car body's ride much: its deflection (mm over 25 m) is
        # far below the profile's (German low) at these wavelengths
        assert r["carbody_awb_on_deck_m_s2"] == pytest.approx(r["carbody_awb_same_stretch_without_deck_m_s2"],
                                                              rel=0.15)
