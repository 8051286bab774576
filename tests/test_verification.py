"""Verification of the coupled simulator against independent solutions.

* Fryba's series for a constant force crossing a simply supported beam (Euler-Bernoulli
  and shear beam without rotary inertia);
* a modal-superposition model of sprung masses with wheels crossing the beam (plus
  parked instrumented vehicles and a road profile), written from Eqs. (1)-(5),
  (10) and (12) and integrated by ``scipy.integrate.solve_ivp``;
  the references are in ``vbi.verification`` (the book plots the same comparisons);
* order of convergence of the time integration, determinism, static equilibrium and
  chunking invariance.

Conventions of vbi: deflection positive upward, sample k of a record at t = k dt, the
moving vehicle at x = -approach_length at its entry time (approach set to 0 here, so it
enters the bridge at t = 0).
"""
import math

import numpy as np
import pytest

from vbi import roughness, simulation
from vbi.parameters import paper
from vbi.traffic import Traffic
from vbi.verification import (beam_constants, constant_force, correlation, fryba_deflection,
                              modal_vbi, observed_orders as orders, rms, single_span)


def times(rec, dt):
    return np.arange(rec.bridge_disp.shape[0]) * dt


# =========================================================================== (a) Fryba
@pytest.mark.parametrize("shear_area, label", [(1e6, "Euler-Bernoulli"), (2.4, "Timoshenko, no rotary inertia")])
def test_moving_constant_force_matches_fryba(shear_area, label):
    P, v = 100e3, 20.0
    dt = 0.002
    params = single_span(bridge__shear_area_m2=shear_area, bridge__damping_ratio=0.0,
                         integration__duration_s=2.0)
    # a "vehicle" of weight P on a 1e-6 N/m spring with no damping and no wheel mass is a
    # constant force: the suspension transmits 1e-6 N/m x (um) ~ 1e-10 N
    force = constant_force(params, force_n=P, speed_m_s=v)
    rec = simulation.simulate(params, force)
    t = times(rec, dt)
    for j, x in enumerate(params.bridge_x_m):
        # 400 terms: the tail of the shear part of the series is 4/(pi^2 N) of a 3.5 %
        # share of the deflection, < 1e-4 of the peak
        ref = fryba_deflection(params.bridge, P, v, x, t, n_terms=400)
        peak = np.abs(ref).max()
        err = np.abs(rec.bridge_disp[:, j] - ref).max() / peak
        # Measured over the crossing and 0.5 s of free vibration, 60 elements, dt = 2 ms:
        # EB 0.11 % (midspan) - 0.33 % (quarter points), Timoshenko 0.19 - 0.37 %.  The error
        # is the trapezoidal period error of modes 2-3 ((w dt)^2/12 = 0.3-1.3 % per cycle;
        # it drops to 0.03 % at dt = 0.5 ms) plus, for the shear beam, the Hermite load vector
        # (2e-4, see test_beam).  1 % of the peak leaves a factor 2.5 of margin.
        assert err < 0.01, (label, x, err)
    # the peak itself: 0.64 mm (EB) / 0.66 mm (shear) at midspan, i.e. the static value
    # P L^3 / 48 EI (+ P L / 4 G A_s) = 0.59 (0.61) mm times 1.084 (1.086), close to
    # 1 + alpha for the speed parameter alpha = v / (2 f_1 L) = 0.085
    EI, GAs, _ = beam_constants(params.bridge)
    static = P * 30.0**3 / (48 * EI) + P * 30.0 / (4 * GAs)
    assert 1.05 < np.abs(rec.bridge_disp[:, 1]).max() / static < 1.12


# =========================================================================== (b) sprung mass
TRUCK = dict(speed_m_s=20.0, body_mass_kg=10e3, stiffness_n_m=400e3, damping_n_s_m=8e3, wheel_mass_kg=100.0)


SPRUNG_DT = 0.001


def sprung_run(parked_at, **kw):
    params = single_span(instrumented__positions_m=parked_at, record__bridge_x_m=[7.5, 15.0],
                         integration__duration_s=2.5, integration__dt_s=SPRUNG_DT, **kw)
    return params, simulation.simulate(params, Traffic.single(**TRUCK))


@pytest.fixture(scope="module")
def modal_reference():
    """Modal solutions (disp, acc, parked acc) for no parked vehicle / one at midspan."""
    out = {}
    for parked_at in ((), (15.0,)):
        params = single_span(instrumented__positions_m=list(parked_at), record__bridge_x_m=[7.5, 15.0],
                             integration__duration_s=2.5, integration__dt_s=SPRUNG_DT)
        ins = params.instrumented
        parked = [(x, ins.body_mass_kg, ins.stiffness_n_m, ins.damping_n_s_m, ins.wheel_mass_kg) for x in parked_at]
        t = np.arange(simulation.n_samples(params, Traffic.single(**TRUCK))) * SPRUNG_DT
        out[parked_at] = modal_vbi(params, [(0.0, TRUCK)], parked, t, np.array(params.bridge_x_m))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("parked_at", [(), (15.0,)])
def test_sprung_mass_crossing_matches_modal_solution(parked_at, modal_reference):
    params, rec = sprung_run(list(parked_at))
    disp, acc, pacc = modal_reference[parked_at]
    assert rec.bridge_disp.shape == disp.shape
    for j, x in enumerate(params.bridge_x_m):
        # Displacement: measured 0.07-0.09 % of the peak (0.45-0.74 mm).  Sources: modal
        # truncation of the shear deflection (20 modes: 0.07 % of the static value), the
        # Hermite load vector in the shear-flexible elements (2e-4) and time stepping.
        # 1 % of the peak.
        err = np.abs(rec.bridge_disp[:, j] - disp[:, j]).max() / np.abs(disp[:, j]).max()
        assert err < 0.01, (x, err)
        # Acceleration (1-60 Hz content, peak 0.055 m/s^2): measured correlation 0.990-0.991,
        # rms ratio 1.011-1.012.  The FE side adds a spurious excitation at the element
        # passing frequency v / l = 40 Hz (Euler-Bernoulli Hermite contact functions inside
        # shear-flexible elements; it vanishes for G A_s -> inf: correlation 0.9998) and the
        # recorded bridge acceleration lags by dt/2 (see test_bridge_acceleration_is_at_sample_time).
        # Bounds: correlation > 0.98, rms within 3 %.
        c = correlation(rec.bridge_acc[:, j], acc[:, j])
        ratio = rms(rec.bridge_acc[:, j]) / rms(acc[:, j])
        assert c > 0.98 and abs(ratio - 1.0) < 0.03, (x, c, ratio)
    for i in range(len(parked_at)):
        # Parked body acceleration (the study's measurement; the 0.58 Hz suspension filters
        # out the 40 Hz content): measured correlation 0.99999, rms ratio 1.00001, largest
        # difference 0.96 % of the 8.5 mm/s^2 peak.  Bounds 0.9995, 1 %, 3 %.
        a_fe, a_mod = rec.vehicle_acc[:, i], pacc[:, i]
        assert correlation(a_fe, a_mod) > 0.9995
        assert abs(rms(a_fe) / rms(a_mod) - 1.0) < 0.01
        assert np.abs(a_fe - a_mod).max() < 0.03 * np.abs(a_mod).max()


CAR = dict(speed_m_s=25.0, body_mass_kg=1500.0, stiffness_n_m=30e3, damping_n_s_m=3e3, wheel_mass_kg=50.0)
SLOW_TRUCK = dict(TRUCK, speed_m_s=15.0)


def wavy_road(amplitude_m=0.01, wavelength_m=5.0, phase=0.3):
    w = 2 * math.pi / wavelength_m
    return (lambda x: amplitude_m * np.sin(w * x + phase),
            lambda x: amplitude_m * w * np.cos(w * x + phase))


def wavy_case(contact="hermite"):
    params = single_span(instrumented__positions_m=[7.5, 15.0], record__bridge_x_m=[7.5, 15.0],
                         integration__duration_s=2.6, integration__dt_s=SPRUNG_DT,
                         bridge__contact_shape_functions=contact)
    moving = [(0.0, SLOW_TRUCK), (0.5, CAR)]
    cols = {key: [veh[key] for _, veh in moving] for key in TRUCK}
    return params, moving, Traffic(["truck", "car"], [t for t, _ in moving], **cols)


@pytest.fixture(scope="module")
def wavy_modal():
    """The modal solution of the wavy-road case (the FE contact functions do not enter it)."""
    params, moving, traffic = wavy_case()
    ins = params.instrumented
    parked = [(x, ins.body_mass_kg, ins.stiffness_n_m, ins.damping_n_s_m, ins.wheel_mass_kg)
              for x in ins.positions_m]
    t = np.arange(simulation.n_samples(params, traffic)) * SPRUNG_DT
    return modal_vbi(params, moving, parked, t, np.array(params.bridge_x_m), road=wavy_road())


@pytest.mark.slow
@pytest.mark.parametrize("contact", ["hermite", "interdependent"])
def test_two_vehicles_on_a_wavy_road_match_modal_solution(contact, wavy_modal):
    """A truck (15 m/s, enters at 0 s) overtaken on the bridge by a car (25 m/s, enters at
    0.5 s; both on the same element at 1.25 s, x = 18.75 m), two parked vehicles at L/4 and
    L/2 and a sinusoidal road (10 mm, 5 m wavelength): several contact blocks in the band,
    the restart of the factorisation, vehicles leaving, and the roughness terms of
    Eqs. (31)-(32)."""
    params, moving, traffic = wavy_case(contact)
    r, _ = wavy_road()
    x0, x1 = simulation.road_extent(params)
    xg = roughness.grid(x0, x1, params.roughness.grid_step_m)
    rec = simulation.simulate(params, traffic, roughness.Profile(xg, r(xg)))
    disp, acc, pacc = wavy_modal
    assert disp.shape == rec.bridge_disp.shape
    for j in range(2):
        # displacement: measured 0.06-0.08 % of the peak; bound 1 % as above
        err = np.abs(rec.bridge_disp[:, j] - disp[:, j]).max() / np.abs(disp[:, j]).max()
        assert err < 0.01, (j, err)
        # parked body: measured correlation 0.9998, rms ratio 1.0002, largest difference 2.5 %
        # of the 6-8 mm/s^2 peak; bounds 0.999, 1 %, 5 %
        assert correlation(rec.vehicle_acc[:, j], pacc[:, j]) > 0.999
        assert abs(rms(rec.vehicle_acc[:, j]) / rms(pacc[:, j]) - 1.0) < 0.01
        assert np.abs(rec.vehicle_acc[:, j] - pacc[:, j]).max() < 0.05 * np.abs(pacc[:, j]).max()
    for j in range(2):
        # Bridge acceleration.  With the paper's Eq. (7) cubics inside the shear-flexible
        # elements the truck's element-passing frequency v / l = 15 / 0.5 = 30 Hz, on mode 3
        # (31.6 Hz), becomes a spurious resonant load: correlation 0.961, rms ratio 1.029.
        # With the element's own (interdependent) functions: 0.996-0.998 and 1.001-1.003.
        # Bounds: correlation 0.98, rms within 3 %; for Eq. (7) the defect must show.
        c = correlation(rec.bridge_acc[:, j], acc[:, j])
        ratio = rms(rec.bridge_acc[:, j]) / rms(acc[:, j])
        if contact == "interdependent":
            assert c > 0.98 and abs(ratio - 1.0) < 0.03, (j, c, ratio)
        else:
            assert c < 0.98, (j, c, ratio)


@pytest.mark.slow
def test_bridge_acceleration_converges_under_mesh_refinement(modal_reference):
    """With interdependent contact functions the correlation with the modal solution is
    0.996 / 0.995 / 0.993 at 30 / 60 / 120 elements.  (With Eq. (7) it drifts away,
    0.997 / 0.991 / 0.962: the spurious element-passing load grows with
    phi = 12 EI / (G A_s l^2), 130 at 60 elements, 520 at 120.)"""
    _, acc, pacc = modal_reference[(15.0,)]
    corr = {}
    for ne in (60, 120):
        _, rec = sprung_run([15.0], bridge__n_elements=ne, bridge__contact_shape_functions="interdependent")
        corr[ne] = correlation(rec.bridge_acc[:, 1], acc[:, 1])
        # the parked vehicle's acceleration is barely affected (0.99998 at 120 elements)
        assert correlation(rec.vehicle_acc[:, 0], pacc[:, 0]) > 0.9995
    # a converging discretisation does not drift away from the reference when refined
    assert corr[120] > 0.98 and corr[120] > corr[60] - 0.005, corr


def test_bridge_acceleration_is_at_sample_time():
    """Sample k of ``bridge_acc`` must be the acceleration at t = k dt, like ``bridge_disp``.

    The second central difference of the displacement record is a second-order estimate
    of the acceleration at t_k (for this scheme it equals (v_{k+1} - v_{k-1}) / 2 dt).
    Any second-order acceleration at t_k differs from it by O((w dt)^2 / 12) (< 1.3 % for
    the 31.6 Hz mode at dt = 2 ms).  (A record of (v_k - v_{k-1}) / dt, centred at
    t_{k - 1/2}, would miss by 8-11 % rms, halving with dt: first order.)"""
    dt = 0.002
    params = single_span(instrumented__positions_m=[15.0], record__bridge_x_m=[7.5, 15.0],
                         integration__duration_s=2.0, integration__dt_s=dt)
    rec = simulation.simulate(params, Traffic.single(**TRUCK))
    d = rec.bridge_disp
    d2 = (d[2:] - 2 * d[1:-1] + d[:-2]) / dt**2
    mismatch = rms(rec.bridge_acc[1:-1] - d2) / rms(d2)
    assert mismatch < 0.02, mismatch


# =========================================================================== (c) convergence
DTS = (0.004, 0.002, 0.001, 0.0005)
BEAMS = {"euler_bernoulli": 1e6, "timoshenko": 2.4}   # shear area, m^2


@pytest.fixture(scope="module")
def dt_study():
    """The truck crossing the coarse-meshed beam (20 elements) with a parked vehicle at
    midspan, for four steps and both beams.  Damping 5 % on modes 1 and 3: without it the
    response carries the undamped entry transient of modes >= 3 (35-75 Hz), whose
    trapezoidal phase error (w dt)^2 w t / 12 exceeds 1 rad at dt >= 1 ms, so the errors
    would not yet be in the asymptotic range (measured orders 0.9-1.6 undamped)."""
    out = {}
    for beam_name, shear_area in BEAMS.items():
        for dt in DTS:
            params = single_span(bridge__shear_area_m2=shear_area, bridge__n_elements=20,
                                 bridge__damping_ratio=0.05, instrumented__positions_m=[15.0],
                                 record__bridge_x_m=[15.0], integration__dt_s=dt,
                                 integration__duration_s=2.0, integration__modes_of_interest=1)
            out[beam_name, dt] = simulation.simulate(params, Traffic.single(**TRUCK))
    return out


def observed_orders(dt_study, beam_name, channel):
    """vbi.verification.observed_orders at t = 0.2 ... 1.45 s.  The window keeps clear of
    the entry (t = 0) and exit (t = 1.5 s) of the truck, where its load ramps linearly
    from / to zero at a support: the acceleration has a kink there, which a difference
    quotient resolves only to O(dt) for a sample or two."""
    return orders([getattr(dt_study[beam_name, dt], channel)[:, 0] for dt in DTS], DTS,
                  window_s=(0.2, 1.45))


@pytest.mark.parametrize("beam_name", list(BEAMS))
def test_second_order_convergence_of_displacement(dt_study, beam_name):
    p = observed_orders(dt_study, beam_name, "bridge_disp")
    assert np.all((1.8 < p) & (p < 2.2)), p     # measured 1.999, 2.000 (both beams)


# The accelerations are checked on the Euler-Bernoulli beam, where the contact functions
# are C1 along the road whatever their form; on a shear-flexible mesh the consistent
# (interdependent) contact functions have slope jumps at the nodes, so the convective
# wheel terms jump at every element crossing and accelerations converge at first order
# in time there (measured 0.6-0.9 with them), although the response is more accurate.
def test_second_order_convergence_of_vehicle_acceleration(dt_study):
    p = observed_orders(dt_study, "euler_bernoulli", "vehicle_acc")
    assert np.all((1.8 < p) & (p < 2.2)), p     # measured 1.953, 2.005


def test_second_order_convergence_of_bridge_acceleration(dt_study):
    # The acceleration carries more high-frequency content than the displacement, so only
    # the finest pair (1 ms -> 0.5 ms) is in the asymptotic range: measured 1.69, 2.01 with
    # the centred (v_{k+1} - v_{k-1}) / 2 dt (the uncentred (v_k - v_{k-1}) / dt gave 1.39,
    # 1.32, tending to 1).
    p = observed_orders(dt_study, "euler_bernoulli", "bridge_acc")
    assert 1.8 < p[-1] < 2.2, p


# =========================================================================== (d)-(f)
def paper_run(seed, duration_s=20.0):
    params = paper(roughness__iso_class="A", seed=seed, integration__duration_s=duration_s)
    return simulation.simulate(params)


def test_deterministic_for_a_seed():
    a, b = paper_run(2021), paper_run(2021)
    assert np.abs(a.vehicle_acc).max() > 1e-4          # traffic did reach the sensors
    assert np.array_equal(a.vehicle_acc, b.vehicle_acc)
    assert np.array_equal(a.bridge_acc, b.bridge_acc) and np.array_equal(a.bridge_disp, b.bridge_disp)
    c = paper_run(2022)
    assert c.vehicle_acc.shape == a.vehicle_acc.shape
    assert not np.allclose(c.vehicle_acc, a.vehicle_acc, rtol=0, atol=1e-6)


@pytest.mark.parametrize("iso_class", ["none", "A"])
def test_static_equilibrium_without_traffic(iso_class):
    # parked vehicles only (on a rough road they rest on the profile): nothing moves.
    params = paper(roughness__iso_class=iso_class, integration__duration_s=2.0,
                   record__bridge_x_m=[3.0, 7.5, 15.0, 22.5, 29.0])
    rec = simulation.simulate(params, Traffic.empty())
    # Only round-off drives the system: the residual K d0 - F is ~1e-16 of the ~1e11 N/m
    # stiffness terms times the 1e-4 m deflection.  Measured: bridge 1.5e-12 m/s^2,
    # bodies 1e-14 m/s^2 (filtered by their suspensions), displacement drift 7e-13 of d0,
    # all bounded (the same over 20 s).  Bounds 1e-11, 1e-13 and 1e-11 relative.
    assert np.abs(rec.vehicle_acc).max() < 1e-13
    assert np.abs(rec.bridge_acc).max() < 1e-11
    d0 = rec.bridge_disp[0]
    assert np.abs(d0).min() > 1e-6                      # the bridge does carry the vehicles
    assert np.abs(rec.bridge_disp - d0).max() < 1e-11 * np.abs(d0).max()


def test_chunking_does_not_change_results(monkeypatch):
    params = paper(roughness__iso_class="A", integration__duration_s=6.0)
    whole = simulation.simulate(params)
    monkeypatch.setattr(simulation, "CHUNK_STEPS", 7)
    pieces = simulation.simulate(params)
    for field in ("vehicle_acc", "bridge_acc", "bridge_disp"):
        assert np.array_equal(getattr(whole, field), getattr(pieces, field)), field


def test_observed_orders_of_a_known_error():
    # records equal to sin(t) + C dt^p on a 1 s window: the observed order is p
    dts = (0.02, 0.01, 0.005, 0.0025)
    for p in (1.0, 2.0):
        recs = [np.sin(np.arange(int(round(1 / dt)) + 1) * dt) + 3.0 * dt**p * np.cos(
            np.arange(int(round(1 / dt)) + 1) * dt) for dt in dts]
        np.testing.assert_allclose(orders(recs, dts), p, rtol=1e-9)
