"""Closed forms of the sprung-mass vehicle against the paper's numbers and an ODE solver."""
import numpy as np
import scipy.signal

from vbi import vehicles
from vbi.parameters import paper


def test_paper_vehicle_bounce_and_damping():
    ins = paper().instrumented          # Table 3: 1500 kg, 20 kN/m, 3 kN s/m
    assert abs(vehicles.bounce_frequency_hz(ins.body_mass_kg, ins.stiffness_n_m) - 0.581) < 1e-3  # "0.6 Hz"
    assert abs(vehicles.damping_ratio(ins.body_mass_kg, ins.stiffness_n_m, ins.damping_n_s_m) - 0.2739) < 1e-4


def test_transmissibility_matches_the_equation_of_motion():
    m, k, c = 1500.0, 2e4, 3e3
    f = np.array([0.01, 0.3, 0.58, 3.9, 14.95, 31.61])
    # m q'' + c (q' - u') + k (q - u) = 0  ->  Q/U = (c s + k) / (m s^2 + c s + k)
    _, h = scipy.signal.freqs([c, k], [m, c, k], worN=2 * np.pi * f)
    np.testing.assert_allclose(vehicles.transmissibility(f, m, k, c), h, rtol=1e-12)
    H = np.abs(vehicles.transmissibility(f, m, k, c))
    assert abs(H[0] - 1) < 1e-3 and H[2] > 1.5                 # quasi-static, resonant
    np.testing.assert_allclose(H[3:], c / (m * 2 * np.pi * f[3:]), rtol=0.06)   # c / (m w) far above
