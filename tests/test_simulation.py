"""The Python layer of the simulator: a stored short run, reproduced to the last bit.

The reference is a 2 s run with four moving vehicles (one leaves the road before the end, two
are on the bridge together, one never reaches it), parked cars and roughness class A, for both
contact shape functions; ``tests/data/short_run_reference.npz`` holds its record arrays
(vehicle_acc, bridge_acc, bridge_disp), their SHA-256 and the fingerprint of the machine that
computed them (CPU model and SIMD features, numpy and numba versions).

Three claims are tested, in fresh processes with 1 and with 2 BLAS threads:

- the record does not depend on the number of BLAS threads (bit for bit);
- on a machine with the reference's fingerprint the record is bit-identical to the stored one;
- on any machine it agrees with the stored arrays to 1e-9 of each channel's largest value.
  Bits differ between CPU families (seen: the same commit on two x86-64 machines, one with
  AVX-512): numpy's SIMD reductions and OpenBLAS pick their kernels by CPU, and the order of
  a floating-point sum is part of its result. A change of the model or the scheme moves a
  record by far more than 1e-9 (a 1 % change of one stiffness: ~1e-3).

History: until 2026-12-20 only the digests were stored, first computed by the code before
the kernel's data was given names (commit 0d3eb75) and unchanged by that refactoring, then
changed on purpose twice, each time in a commit of its own: when each step's solve moved to
the twisted factor of the constant part plus a Woodbury correction (other round-off: ~3e-11
relative), and when the static equilibrium moved from ``np.linalg.solve`` (whose last bits
depended on the number of BLAS threads) to the kernel's own band factorisation. On a new
machine (AMD EPYC, AVX-512) the unchanged code of that last commit gave other digests, which
is why the arrays themselves are stored now, computed there by that code.  Regenerated on
2026-12-21 (AMD EPYC, AVX2) when the road profile's cosine sum became a phasor recurrence
(profile heights change by < 1e-13 of their amplitude sum; the records by <= 6e-11 of each
channel's largest value against the previous arrays).
Regenerate with
``python tests/test_simulation.py --write-reference`` only in a commit that says why.
"""
import ast
import graphlib
import hashlib
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vbi import beam, simulation
from vbi.errors import ParameterError
from vbi.parameters import paper
from vbi.traffic import Traffic

# a car fast enough to leave the road (x = 60 m) at t = 1.8 s, a truck on the bridge together
# with it, a second car reaching the bridge at t = 1.5 s, a truck still on the approach at 2 s
SHORT_TRAFFIC = dict(vehicle_class=["car", "truck", "car", "truck"], entry_time_s=[0.0, 0.05, 0.3, 1.0],
                     speed_m_s=[50.0, 30.0, 25.0, 20.0], body_mass_kg=[1200.0, 15000.0, 2500.0, 8000.0],
                     stiffness_n_m=[2.0e4, 3.5e5, 3.0e4, 2.5e5], damping_n_s_m=[3.0e3, 8.0e3, 4.0e3, 6.0e3],
                     wheel_mass_kg=[50.0, 100.0, 50.0, 100.0])

CONTACTS = ("hermite", "interdependent")
FIELDS = ("vehicle_acc", "bridge_acc", "bridge_disp")
REFERENCE = Path(__file__).parent / "data" / "short_run_reference.npz"
RELATIVE_TOLERANCE = 1e-9


def short_run(contact: str):
    """The stored short run: 2 s, roughness A, ``contact`` shape functions."""
    params = paper(roughness__iso_class="A", bridge__contact_shape_functions=contact,
                   integration__duration_s=2.0, record__bridge_x_m=[3.0, 7.5, 15.0, 22.5, 29.0])
    return simulation.simulate(params, Traffic(**SHORT_TRAFFIC))


def record_sha256(rec) -> str:
    """SHA-256 of the record's vehicle_acc, bridge_acc and bridge_disp bytes, in that order."""
    h = hashlib.sha256()
    for f in FIELDS:
        h.update(np.ascontiguousarray(getattr(rec, f)).tobytes())
    return h.hexdigest()


def machine_fingerprint() -> str:
    """What decides the last bits of a float computation here: CPU, SIMD features, versions."""
    import numba
    model, flags = platform.processor(), set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                model = value.strip()
            elif key.strip() == "flags":
                flags = set(value.split())
    except OSError:
        pass
    simd = sorted(flags & {"sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512bw", "avx512vl"})
    return json.dumps(dict(machine=platform.machine(), cpu=model, simd=simd,
                           numpy=np.__version__, numba=numba.__version__), sort_keys=True)


def write_arrays(path: Path) -> dict[str, str]:
    """Run both contacts, save their arrays to ``path`` (npz), return their digests."""
    arrays, digests = {}, {}
    for c in CONTACTS:
        rec = short_run(c)
        digests[c] = record_sha256(rec)
        arrays.update({f"{c}.{f}": getattr(rec, f) for f in FIELDS})
    np.savez_compressed(path, **arrays, digests=json.dumps(digests), fingerprint=machine_fingerprint())
    return digests


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The short runs made by fresh processes with 1 and 2 BLAS threads: {threads: npz}."""
    out = {}
    for threads in (1, 2):
        path = tmp_path_factory.mktemp(f"threads{threads}") / "run.npz"
        env = dict(os.environ, OMP_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS=str(threads),
                   MKL_NUM_THREADS=str(threads))
        r = subprocess.run([sys.executable, __file__, "--out", str(path)], capture_output=True, text=True,
                           env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        out[threads] = np.load(path)
    return out


def test_short_run_is_bit_identical_whatever_the_blas_threads(runs):
    one, two = runs[1], runs[2]
    assert json.loads(str(one["digests"])) == json.loads(str(two["digests"]))
    for c in CONTACTS:
        for f in FIELDS:
            np.testing.assert_array_equal(one[f"{c}.{f}"], two[f"{c}.{f}"])


def test_short_run_matches_the_stored_arrays(runs):
    ref = np.load(REFERENCE)
    for c in CONTACTS:
        for f in FIELDS:
            new, old = runs[2][f"{c}.{f}"], ref[f"{c}.{f}"]
            assert new.shape == old.shape, (c, f)
            scale = np.abs(old).max(axis=0)
            assert np.all(scale > 0), (c, f)
            worst = (np.abs(new - old).max(axis=0) / scale).max()
            assert worst <= RELATIVE_TOLERANCE, f"{c}.{f}: {worst:.2e} of the channel's largest value"


def test_short_run_is_bit_identical_to_the_stored_digest_on_its_machine(runs):
    ref = np.load(REFERENCE)
    if str(ref["fingerprint"]) != machine_fingerprint():
        pytest.skip("stored digests come from another CPU or numpy/numba version: "
                    "the tolerance test above stands in")
    assert json.loads(str(runs[2]["digests"])) == json.loads(str(ref["digests"]))


def test_short_run_exercises_every_kernel_path():
    # the digest only protects what the run goes through: entry, approach, bridge (two
    # vehicles at once), exit road and leaving the road
    t = Traffic(**SHORT_TRAFFIC)
    x0, x1 = simulation.road_extent(paper())
    on = lambda ts: [bool(0.0 <= x0 + v * (ts - e) <= 30.0) for e, v in zip(t.entry_time_s, t.speed_m_s)]
    assert sum(on(1.1)) == 2
    assert t.exit_time_s(x1 - x0)[0] < 2.0
    assert x0 + t.speed_m_s[3] * (2.0 - t.entry_time_s[3]) < 0.0


@pytest.mark.parametrize("changes,words", [
    # the paper's mode 3 (31.61 Hz) needs dt <= 1 / (10 x 31.61) = 3.16 ms
    (dict(integration__dt_s=0.01), ["integration.dt_s = 0.01", "too coarse", "mode 3", "31.61", "<= 0.00316 s",
                                    "10 steps per period"]),
    (dict(integration__dt_s=0.002, integration__min_steps_per_period=200), ["integration.dt_s", "too coarse"]),
    (dict(bridge__n_elements=2, integration__modes_of_interest=5, bridge__damping_modes=[1, 2]),
     ["integration.modes_of_interest = 5", "only 4 bending modes", "bridge.n_elements"]),
])
def test_time_step_check_names_the_parameter(changes, words):
    params = paper(**changes)   # loading accepts it: the check needs the beam's modes
    with pytest.raises(ParameterError) as exc:
        simulation.check_time_step(params)
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))
    # simulate refuses before generating traffic or roughness, and so does build_model
    with pytest.raises(ParameterError, match="integration"):
        simulation.simulate(params, Traffic.empty(), duration_s=0.1)
    with pytest.raises(ParameterError, match="integration"):
        simulation.build_model(params, None)


def test_time_step_check_bound_is_the_highest_mode_of_interest():
    params = paper()
    f3 = beam.natural_frequencies(params.bridge, 3)[-1]
    dt_max = 1.0 / (10 * f3)
    simulation.check_time_step(paper(integration__dt_s=dt_max * (1 - 1e-9)))
    with pytest.raises(ParameterError):
        simulation.check_time_step(paper(integration__dt_s=dt_max * (1 + 1e-9)))
    simulation.check_time_step(paper(integration__dt_s=0.01, integration__modes_of_interest=1))


def test_static_equilibrium_is_what_the_simulation_starts_from():
    params = paper(roughness__iso_class="B")
    profile = simulation.default_profile(params)
    d0, q0 = simulation.static_equilibrium(params, profile)
    b, ins = params.bridge, params.instrumented
    # [k_b]_ff u_f = F_f with the weights spread by the contact shape functions
    _, K = beam.assemble(b)
    H = beam.interpolation_matrix(b, ins.positions_m)
    F = -H.T @ np.full(len(ins.positions_m), (ins.body_mass_kg + ins.wheel_mass_kg) * params.integration.gravity_m_s2)
    free = beam.free_dofs(b.n_elements)
    np.testing.assert_allclose(K[np.ix_(free, free)] @ d0[free], F[free], rtol=0, atol=1e-9 * np.abs(F).max())
    assert np.all(d0[beam.fixed_dofs(b.n_elements)] == 0.0)
    # each body rests on its spring over the road: {N}^T u + r(x)
    r = np.interp(ins.positions_m, profile.x_m, profile.r_m)
    np.testing.assert_allclose(q0, H @ d0 + r, rtol=0, atol=1e-12)  # grid interpolation: round-off
    assert np.abs(r).max() > 1e-4            # class B: the road does move the bodies
    # the model the kernel runs is built on it, and the smooth road is the default
    model = simulation.build_model(params, profile)
    assert np.array_equal(model.static_displacement, d0)
    assert np.array_equal(model.parked.state[:, 0], q0)
    assert np.array_equal(model.parked.state[:, 1:], np.zeros((3, 2)))
    d_flat, q_flat = simulation.static_equilibrium(params)
    assert np.array_equal(d_flat, d0)
    np.testing.assert_allclose(q_flat, H @ d0, rtol=0, atol=1e-15)
    # without parked vehicles nothing deflects
    d_none, q_none = simulation.static_equilibrium(paper(instrumented__positions_m=[], record__bridge_x_m=[15.0]))
    assert not d_none.any() and q_none.shape == (0,)


def test_many_vehicles_on_the_bridge_at_once():
    # six identical vehicles side by side move as one vehicle with six times the masses,
    # stiffness and damping: the step's correction for six blocks (beyond the kernel's
    # initial workspace) against a single block
    params = paper(roughness__iso_class="B", integration__duration_s=3.0)
    one = dict(speed_m_s=[25.0], body_mass_kg=[2000.0], stiffness_n_m=[3e4], damping_n_s_m=[3e3],
               wheel_mass_kg=[60.0])
    six = Traffic(["car"] * 6, [0.2] * 6, *([v[0]] * 6 for v in one.values()))
    lumped = Traffic(["car"], [0.2], one["speed_m_s"], *([6 * v[0]] for k, v in one.items() if k != "speed_m_s"))
    a, b = simulation.simulate(params, six), simulation.simulate(params, lumped)
    for field in ("vehicle_acc", "bridge_acc", "bridge_disp"):
        x, y = getattr(a, field), getattr(b, field)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-9 * np.abs(y).max())
    assert np.abs(b.bridge_disp - b.bridge_disp[0]).max() > 1e-4   # the lumped vehicle does load the bridge


def _vbi_imports(path: Path) -> set[str]:
    """Top-level vbi modules a file imports anywhere (module level or inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            out |= {node.module.split(".")[0]} if node.module else {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "vbi":
            out |= {node.module.split(".")[1]} if "." in node.module else {a.name for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[1] for a in node.names if a.name.startswith("vbi.")}
    return out


def test_no_import_cycle_and_the_kernel_at_the_bottom():
    pkg = Path(simulation.__file__).parent
    graph = {p.stem: _vbi_imports(p) & {q.stem for q in pkg.glob("*.py")} for p in pkg.glob("*.py")}
    list(graphlib.TopologicalSorter(graph).static_order())  # raises CycleError on a cycle
    assert graph["integration"] == set()                  # the kernel imports nothing from vbi
    assert graph["banded"] == {"integration"}             # the factorisations: the kernel's constants only
    assert graph["kernel_data"] == {"integration"}
    assert not graph["parameters"] & {"beam", "integration", "kernel_data", "simulation"}
    assert not graph["beam"] & {"kernel_data", "simulation"}


if __name__ == "__main__":
    # --out PATH: this process's arrays (the tests); --write-reference: new stored reference
    if sys.argv[1:2] == ["--out"]:
        write_arrays(Path(sys.argv[2]))
    elif sys.argv[1:] == ["--write-reference"]:
        REFERENCE.parent.mkdir(exist_ok=True)
        print(json.dumps(write_arrays(REFERENCE), indent=1))
    else:
        sys.exit("usage: python tests/test_simulation.py --out PATH | --write-reference")
