"""The moving instrumented vehicle (``drive_by``, issue 9 item 2) against the closed form.

The closed form (:mod:`vbi.driveby`, Yang, Lin & Yau 2004) is a moving force on the modal
beam and a sprung mass driven by the contact point; it is itself checked here against a
numerical ODE solution.  The simulated record of one crossing must follow it below 10 Hz
(the vehicle's own mode and the split bridge line): above, the finite-element record also
carries the mesh's response to the load passing from element to element, which the
trapezoidal rule does not damp and which no closed form has.
"""
import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from vbi import beam, cli, driveby, simulation
from vbi.errors import ParameterError
from vbi.parameters import default_path, paper
from vbi.record import Record
from vbi.traffic import Traffic

PAPER = str(default_path())


def alone(speed, **more):
    """One crossing of the bare bridge (no damping, no traffic), entering at x = 0."""
    kw = dict(traffic__n_vehicles=0, instrumented__positions_m=[], instrumented__wheel_mass_kg=0.0,
              record__bridge_x_m=[15.0], integration__duration_s=30.0 / speed, integration__dt_s=0.0005,
              road__approach_length_m=0.0, road__exit_length_m=0.0, bridge__damping_ratio=0.0,
              drive_by={"speed_m_s": speed, "entry_times_s": [0.0]})
    kw.update(more)
    return paper(**kw)


@pytest.mark.slow
@pytest.mark.parametrize("speed", [10.0, 20.0])
def test_single_crossing_follows_the_closed_form(speed):
    p = alone(speed)
    rec = simulation.simulate(p)
    b, ins = p.bridge, p.instrumented
    f = [beam.timoshenko_frequency(b, n) for n in range(1, 301)]
    cf = driveby.crossing(f, b.length_m, b.mass_per_length_kg_m, speed, ins.body_mass_kg, ins.stiffness_n_m,
                          ins.damping_n_s_m, 0.0, p.integration.gravity_m_s2, rec.fs)
    n = min(rec.n_samples, cf["time_s"].size)
    assert n >= rec.n_samples - 1
    sos = scipy.signal.butter(6, 10.0, fs=rec.fs, output="sos")
    sim, ref = (scipy.signal.sosfiltfilt(sos, a) for a in (rec.driveby_acc[:n, 0], cf["acceleration"][:n]))
    assert np.abs(sim - ref).max() < 6e-3 * np.abs(ref).max()
    assert np.sqrt(np.mean((sim - ref) ** 2)) < 3e-3 * np.sqrt(np.mean(ref ** 2))
    np.testing.assert_allclose(rec.driveby_x[:n, 0], speed * rec.time_s[:n], rtol=0, atol=1e-9)


def test_closed_form_body_is_the_ode_solution():
    c, lam = driveby.contact_harmonics(30.0, 18604.05, [3.9, 15.0], 15.0, -14715.0)
    m, k, cv = 1500.0, 2.0e4, 3.0e3
    t = np.linspace(0.0, 2.0, 401)
    out = driveby.body_response(t, c, lam, m, k, cv)
    u = lambda s: (c * np.cos(lam * s)).sum()                          # noqa: E731
    du = lambda s: (-lam * c * np.sin(lam * s)).sum()                  # noqa: E731
    sol = scipy.integrate.solve_ivp(lambda s, y: [y[1], (cv * (du(s) - y[1]) + k * (u(s) - y[0])) / m],
                                    (0, 2), [0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-15)
    np.testing.assert_allclose(out["displacement"], sol.y[0], rtol=0, atol=1e-9 * np.abs(sol.y[0]).max())
    assert out["contact"][0] == pytest.approx(0.0, abs=1e-20)           # enters at the support
    assert driveby.shifted_lines_hz(3.9, 15.0, 30.0) == pytest.approx((3.65, 4.15))


def test_drive_by_vehicle_is_a_moving_vehicle_with_the_instrumented_properties():
    # the same vehicle as traffic gives bit-identical bridge channels; the record adds its body
    p = paper(roughness__iso_class="A", integration__duration_s=2.0,
              drive_by={"speed_m_s": 15.0, "entry_times_s": [0.1, 0.6]})
    ins = p.instrumented
    tr = Traffic(vehicle_class=["car"], entry_time_s=[0.3], speed_m_s=[25.0], body_mass_kg=[2000.0],
                 stiffness_n_m=[3e4], damping_n_s_m=[4e3], wheel_mass_kg=[50.0])
    rec = simulation.simulate(p, tr)
    same = Traffic(vehicle_class=["car"] * 3, entry_time_s=[0.1, 0.3, 0.6], speed_m_s=[15.0, 25.0, 15.0],
                   body_mass_kg=[ins.body_mass_kg, 2000.0, ins.body_mass_kg],
                   stiffness_n_m=[ins.stiffness_n_m, 3e4, ins.stiffness_n_m],
                   damping_n_s_m=[ins.damping_n_s_m, 4e3, ins.damping_n_s_m],
                   wheel_mass_kg=[ins.wheel_mass_kg, 50.0, ins.wheel_mass_kg])
    ref = simulation.simulate(paper(roughness__iso_class="A", integration__duration_s=2.0), same)
    assert np.array_equal(rec.bridge_acc, ref.bridge_acc) and np.array_equal(rec.vehicle_acc, ref.vehicle_acc)
    assert ref.driveby_acc is None and rec.driveby_acc.shape == rec.driveby_x.shape == (rec.n_samples, 2)
    t = rec.time_s
    assert np.all(rec.driveby_acc[t < 0.1, 0] == 0) and np.all(np.isnan(rec.driveby_x[t < 0.6, 1]))
    on = t >= 0.6
    np.testing.assert_allclose(rec.driveby_x[on, 1], -30.0 + 15.0 * (t[on] - 0.6), atol=1e-9)
    assert np.abs(rec.driveby_acc[t > 0.2, 0]).max() > 1e-6 and np.abs(rec.driveby_acc[t > 0.7, 1]).max() > 1e-6


def test_record_keeps_the_drive_by_channels(tmp_path):
    rec = simulation.simulate(alone(20.0, integration__dt_s=0.002))
    back = Record.load(rec.save(tmp_path / "run.npz"))
    assert np.array_equal(back.driveby_acc, rec.driveby_acc)
    assert np.array_equal(back.driveby_x, rec.driveby_x, equal_nan=True)


def test_duration_null_waits_for_the_last_crossing():
    p = alone(10.0, integration__duration_s=None, integration__dt_s=0.002,
              drive_by={"speed_m_s": 10.0, "entry_times_s": [0.0, 2.0]})
    assert simulation.n_samples(p, simulation.default_traffic(p)) == 2501   # 2 s + 30 m at 10 m/s


@pytest.mark.parametrize("bad, words", [
    ({"speed_m_s": 0, "entry_times_s": [0]}, "drive_by.speed_m_s = 0: must be a number > 0 and <= 60"),
    ({"speed_m_s": 10, "entry_times_s": []}, "drive_by.entry_times_s = []: must be a non-empty list of times"),
    ({"speed_m_s": 10, "entry_times_s": [-1]}, "drive_by.entry_times_s[0] = -1: must be a number >= 0"),
    ({"speed_m_s": 10, "entry_times_s": [5, 1]}, "drive_by.entry_times_s = [5, 1]: must be ascending times"),
    ({"speed_m_s": 10}, "drive_by.entry_times_s: missing key"),
    ({"speed_m_s": 10, "entry_times_s": [0], "lane": 1}, "drive_by"),
])
def test_bad_drive_by_is_named(bad, words):
    with pytest.raises(ParameterError) as e:
        paper(drive_by=bad)
    assert words in str(e.value)


def test_cli_bad_drive_by_one_line_exit_2_nothing_written(tmp_path, capsys):
    argv = ["simulate", PAPER, "--out", str(tmp_path / "run.npz"), "--duration", "1",
            "--set", "drive_by={speed_m_s: -5, entry_times_s: [0]}"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("vbi: error: drive_by.speed_m_s = -5") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
