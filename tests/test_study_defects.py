"""The defect studies on presets ``wheel-flat`` and ``dipped-joint`` and their example scripts:
impact forces against frequency-domain solutions of the same wheel on the same track, the
equivalent one-mass track of Jenkins et al. (1974), and convergence in dt and mesh."""

import csv
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from railvti import load_scenario, simulate
from railvti.contact import impact_force, linear_stiffness, wheel_receptance
from railvti.presets import preset_path
from railvti.track import receptance
from railvti.vehicle import static_wheel_loads

EXAMPLES = Path(__file__).parent.parent / "examples"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def _run_script(script: str, out: Path) -> list[dict]:
    done = subprocess.run([sys.executable, str(EXAMPLES / script), "--quick", "-o", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    stem = script.removesuffix(".py")
    assert (out / f"{stem}.png").stat().st_size > 10_000
    with open(out / f"{stem}.csv") as fh:
        return [{k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(fh)]


# --------------------------------------------------------------------------- the frequency-domain impact model


def test_impact_force_of_a_free_wheel_on_a_rigid_rail_is_m_r_dotdot():
    """Rigid rail, rigid contact, free wheel: the wheel follows r, so F = -m r'' exactly."""
    dt, n, m = 1e-4, 4000, 700.0
    t = np.arange(n) * dt
    w = 2 * np.pi * 25.0  # a whole number of periods in the record: the transform is exact
    r = 1e-3 * np.sin(w * t)
    F = impact_force(r, dt, wheel_receptance(m), lambda f: np.zeros(np.size(f)))
    np.testing.assert_allclose(F, m * w**2 * r, atol=1e-9 * m * w**2 * 1e-3)


def test_impact_force_spring_in_series_is_static_for_slow_profiles():
    """A wheel on a primary spring, contact spring and track spring: far below every resonance
    the force is the profile over the three compliances in series."""
    dt, n = 1e-3, 2000
    r = 1e-3 * np.sin(2 * np.pi * np.arange(n) / n)  # one period in 2 s: 0.5 Hz
    k_p, k_h, k_t = 1e6, 1e9, 8e7
    F = impact_force(r, dt, wheel_receptance(1e-6, k_p), lambda f: np.full(np.size(f), 1 / k_t), k_h)
    np.testing.assert_allclose(F, -r / (1 / k_p + 1 / k_h + 1 / k_t), atol=1e-12)


# --------------------------------------------------------------------------- wheel flat


@pytest.fixture(scope="module")
def flat():
    return _module("wheel_flat")


@pytest.fixture(scope="module")
def flat_preset():
    return load_scenario(preset_path("wheel-flat"))


def test_wheel_flat_example_runs_and_its_impacts_follow_the_frequency_domain(tmp_path, flat):
    rows = _run_script("wheel_flat.py", tmp_path)
    by_speed = {int(r["speed_kmh"]): r for r in rows}
    assert sorted(by_speed) == sorted(flat.QUICK_SPEEDS)
    p0 = rows[0]["static_load_kN"]
    pulled = []
    for v in sorted(set(flat.QUICK_SPEEDS) & set(flat.LINEAR_SPEEDS)):
        r = by_speed[v]
        # linearised contact against the same wheel on the same, stationary track: the time
        # run moves the load across 1-2 bays while the force rings down and keeps the bogie
        # and the other wheels; 3 % of the peak covers both (measured 1 %)
        assert r["linear_peak_kN"] == pytest.approx(r["fd_peak_kN"], rel=0.03)
        assert r["linear_min_kN"] == pytest.approx(r["fd_min_kN"], rel=0.03)
        if r["fd_min_kN"] < -1.5 * p0:  # it would pull on the rail: a Hertz contact opens
            assert r["steps_out_of_contact"] > 0 and r["min_force_kN"] == 0.0
            pulled.append(v)
    # the linear minimum is -0.85 P0 at 20 km/h and -2.87 P0 at 60 km/h: 60 km/h pulls.  The
    # case that stays well in compression is the next test's (15 km/h)
    assert pulled, "no quick case where the linear solution would pull on the rail"
    # a wheel out of contact lands with a larger impact: peaks grow with speed up to the loss
    assert by_speed[20]["peak_force_kN"] < by_speed[60]["peak_force_kN"]
    for r in rows:
        assert r["peak_force_kN"] == pytest.approx(max(r[f"peak_impact_{j}_kN"] for j in range(1, 5)), rel=1e-12)


def test_wheel_flat_contact_is_kept_where_the_linear_solution_stays_in_compression(flat, flat_preset):
    """At 15 km/h the frequency-domain solution with the linearised contact dips to -0.64 P0
    around the first impact (-0.85 P0 at 20 km/h, -0.42 P0 at 10 km/h): the linear contact
    stays well in compression, and the Hertz run keeps contact through all four impacts
    (its least force is 22 kN, 0.36 P0)."""
    sc = flat.flat_case(flat_preset, 15)
    p0 = float(static_wheel_loads(sc.vehicles[0], sc.run.gravity)[0])
    x_j = flat.impact_positions(sc)
    x = np.linspace(x_j[0] - 0.2, x_j[0] + 1.5, 2001)  # the example's window for the linear minimum
    fd_min = flat.flat_force_fd(flat.flat_case(flat_preset, 15, "linear"), x).min()
    assert fd_min > -0.8 * p0, "the case must be one where the linear solution stays well in compression"
    assert fd_min < -0.5 * p0  # and one with a marked dip, not a quasi-static pass
    ds = simulate(sc)
    assert len(x_j) == 4 and ds.leading_wheelset_position.values[-1] > x_j[-1] + 0.5
    assert int(ds.wheel_contact_loss_steps.sel(wheelset=1)) == 0
    assert float(ds.contact_force.sel(wheelset=1).min()) > 0


def test_wheel_flat_history_follows_the_frequency_domain(flat, flat_preset):
    """At 40 km/h with the linearised contact the whole force history after the first impact
    follows the frequency-domain solution within 4 % of its range (the convection of the load
    and the sleeper passing the frequency domain leaves out; the flat's impact forces are 200
    times the level track's sleeper-passing variation)."""
    sc = flat.flat_case(flat_preset, 40, "linear").with_key("run.end", 47.5)
    ds = simulate(sc)
    x, F = ds.leading_wheelset_position.values, ds.contact_force.sel(wheelset=1).values
    p0 = ds.attrs["static_wheel_load"][0]
    near = (x > 44.8) & (x < 46.5)
    fd = flat.flat_force_fd(sc, x[near])
    assert np.abs(F[near] - p0 - fd).max() < 0.04 * np.ptp(fd)


def test_wheel_flat_peak_converges_in_dt_and_rail_mesh(flat_preset):
    """The preset's dt (50 us at 100 km/h) and 2 rail elements per bay: halving dt moves the
    peak by under 1.5 % (Newmark's error is second order; the peak sits on a 0.3 ms rise), and
    4 elements per bay by under 0.5 % (the impact excites the rail below its first
    element-length wave)."""
    sc = flat_preset.with_key("run.end", 47.0)

    def peak(s):
        return float(simulate(s).contact_force.sel(wheelset=1).max())

    p = peak(sc)
    assert peak(sc.with_key("run.time_step", sc.run.time_step / 2)) == pytest.approx(p, rel=0.015)
    assert peak(sc.with_key("track.elements_per_bay", 4)) == pytest.approx(p, rel=0.005)


# --------------------------------------------------------------------------- dipped joint


@pytest.fixture(scope="module")
def joint():
    return _module("dipped_joint")


@pytest.fixture(scope="module")
def joint_preset():
    return load_scenario(preset_path("dipped-joint"))


def test_one_kink_gives_jenkins_p2_on_the_equivalent_track(joint, joint_preset):
    """Jenkins' P2 treats one kink of the rail under the unsprung mass on a one-mass track.
    The same mass on the continuous track in the frequency domain, over a V whose legs are so
    long (20 m) that its kinks do not interact: P2 - P0 is linear in speed (to 0.5 %, the
    low-pass filter's edge effects), and within 10 % of Jenkins' value with the track's
    equivalent mass, stiffness and damping (the one mass holds the track's dynamic stiffness
    only at the P2 frequency; the damping bracket is first order in zeta = 0.09)."""
    x_j = joint_preset.irregularity[0].position
    sc = (joint_preset.with_key("irregularity[0].length", 20.0).with_key("run.start", x_j - 24.0)
          .with_key("run.end", x_j + 24.0).with_key("run.time_step", 5e-5))
    mu = sc.vehicles[0].wheelset_mass / 2
    eq = joint.equivalent_track(sc.track, x_j, mu)
    assert 30.0 < eq.f2 < 60.0 and eq.M > 0 and eq.C > 0  # the P2 mode of the ballasted track
    from railvti.track import static_deflection
    assert eq.K == pytest.approx(1e4 / float(static_deflection(sc.track, [(x_j, 1e4)]).rail_at(x_j)), rel=1e-6)
    p0 = float(static_wheel_loads(sc.vehicles[0], sc.run.gravity)[0])
    k_h = float(linear_stiffness(p0, sc.contact.constant))
    inc = {}
    for v_kmh in (100.0, 250.0):
        s = sc.with_key("run.speed_kmh", v_kmh)
        inc[v_kmh] = joint.kink_p2(s, k_h) - p0
        jen = eq.jenkins_p2(p0, s.irregularity[0].angle, s.run.speed_ms) - p0
        assert inc[v_kmh] == pytest.approx(jen, rel=0.10)
    assert inc[250.0] / inc[100.0] == pytest.approx(2.5, rel=0.005)


def test_dipped_joint_linear_contact_follows_the_frequency_domain(joint, joint_preset):
    """With the linearised contact, P1 and P2 of the time run against the frequency-domain
    solution of the same wheel on the same track: within 3 % and 4 %.  The frequency domain
    keeps the receptance at the joint (mid-span) while the wheel crosses 1.2 m of V over two
    sleepers; P1's 0.5-1 kHz lies near the pinned-pinned resonance, where mid-span and
    sleeper receptances differ most."""
    sc = joint_preset.with_key("contact.model", "linear")
    ds = simulate(sc)
    t, F = ds.time.values, ds.contact_force.sel(wheelset=1).values
    x_j = sc.irregularity[0].position
    veh = sc.vehicles[0]
    p0 = float(static_wheel_loads(veh, sc.run.gravity)[0])
    fd = p0 + joint.joint_force_fd(sc, lambda f: receptance(sc.track, x_j, f).rail,
                                   wheel_receptance(veh.wheelset_mass / 2, veh.primary_stiffness / 2,
                                                    veh.primary_damping / 2),
                                   linear_stiffness(p0, sc.contact.constant))
    t_joint = (x_j - sc.run.start) / sc.run.speed_ms
    P1, P2 = joint.p1_p2(t, F, t_joint)[:2]
    Q1, Q2 = joint.p1_p2(t, fd, t_joint)[:2]
    assert P1 == pytest.approx(Q1, rel=0.03) and P2 == pytest.approx(Q2, rel=0.04)


def test_dipped_joint_converged_in_dt(joint, joint_preset):
    """The preset's 20 us: halving it moves P1 and P2 by under 0.1 % (P1 rises in 0.3 ms)."""

    def p(s):
        ds = simulate(s)
        x_j = s.irregularity[0].position
        return np.array(joint.p1_p2(ds.time.values, ds.contact_force.sel(wheelset=1).values,
                                    (x_j - s.run.start) / s.run.speed_ms)[:2])

    np.testing.assert_allclose(p(joint_preset.with_key("run.time_step", 1e-5)), p(joint_preset), rtol=1e-3)


def test_dipped_joint_example_against_the_frequency_domain_and_jenkins(tmp_path, joint):
    rows = _run_script("dipped_joint.py", tmp_path)
    assert [int(r["speed_kmh"]) for r in rows] == list(joint.QUICK_SPEEDS)
    kept = [r for r in rows if r["steps_out_of_contact"] == 0]
    assert kept, "the slowest runs keep contact"
    for r in kept:
        # Hertz contact against the linearised frequency domain: the contact spring (1.1e9
        # N/m) is in series with the track's 8.6e7 N/m, so Hertz's curvature moves P2 by well
        # under 1 %; the rest is the stationary receptance (4 %, the test above)
        assert r["P2_kN"] == pytest.approx(r["linear_fd_P2_kN"], rel=0.05)
        assert r["P1_kN"] > r["P2_kN"] > r["P0_kN"]
        # against Jenkins: the one-mass track (one kink, 10 %, the test above) times the V's
        # geometry, whose entry kink rings into P2 (the frequency domain over the V and over
        # one kink differ by up to 15 % between 50 and 300 km/h): 25 % in all
        assert r["P2_over_jenkins"] == pytest.approx(1.0, abs=0.25)
        assert r["linear_fd_P2_over_jenkins"] / r["kink_P2_over_jenkins"] == pytest.approx(1.0, abs=0.15)
    for a, b in zip(rows, rows[1:]):
        assert b["P2_kN"] > a["P2_kN"]  # P2 grows with speed (Jenkins: linearly)
