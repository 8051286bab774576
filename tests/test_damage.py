"""bridge.damage: a zone of reduced E I and G A_s (issue 9, item 4).

The finite-element frequencies of the damaged beam are checked against an exact scaling
(a uniform factor f multiplies the stiffness matrix, so every frequency by sqrt(f)) and
against the transfer-matrix solution of :mod:`vbi.damage`, which integrates the continuous
Timoshenko equations segment by segment (no element, no shape function).
"""
import json
import math

import numpy as np
import pytest

from vbi import beam, cli, damage
from vbi.errors import ParameterError
from vbi.parameters import default_path, override, paper

PAPER = str(default_path())


def zone(a, b, f):
    return {"from_m": a, "to_m": b, "stiffness_factor": f}


@pytest.mark.parametrize("f", [0.9, 0.5, 0.1])
def test_uniform_factor_scales_every_frequency_by_its_square_root(f):
    p = paper()
    f0 = beam.natural_frequencies(p.bridge, 8)
    fd = beam.natural_frequencies(override(p, bridge__damage=[zone(0.0, 30.0, f)]).bridge, 8)
    assert np.allclose(fd / f0, math.sqrt(f), rtol=1e-10, atol=0)


def test_reference_is_the_closed_form_for_the_intact_beam():
    b = paper().bridge
    exact = [beam.timoshenko_frequency(b, n) for n in (1, 2, 3)]
    assert np.allclose(damage.frequencies(b, 3), exact, rtol=1e-9)


@pytest.mark.parametrize("where", [(13.5, 16.5), (0.0, 3.0), (21.0, 27.0)])
@pytest.mark.parametrize("f", [0.8, 0.5])
def test_a_zone_lowers_the_frequencies_as_the_transfer_matrix_solution(where, f):
    p = paper()
    q = override(p, bridge__damage=[zone(*where, f)])
    fe, fe0 = beam.natural_frequencies(q.bridge, 3), beam.natural_frequencies(p.bridge, 3)
    ref, ref0 = damage.frequencies(q.bridge, 3), damage.frequencies(p.bridge, 3)
    assert np.all(ref < ref0) and np.all(fe <= fe0)
    assert np.allclose(fe, ref, rtol=5e-4)                  # 60 elements: the mesh error of mode 3
    # the relative drop, where most of the mesh error cancels, to 5e-5 (drops here: 0.3 to 6 %)
    assert np.allclose(fe / fe0, ref / ref0, rtol=5e-5, atol=0)


def test_zone_covers_the_elements_whose_centre_it_holds():
    b = override(paper(), bridge__damage=[zone(13.6, 16.4, 0.5)]).bridge   # centres 13.75 .. 16.25
    f = beam.stiffness_factors(b)
    assert np.flatnonzero(f < 1).tolist() == list(range(27, 33))
    assert damage.segments(b) == [(13.5, 1.0), (3.0, 0.5), (13.5, 1.0)]
    two = override(paper(), bridge__damage=[zone(0.0, 3.0, 0.5), zone(2.0, 5.0, 0.8)]).bridge
    assert beam.stiffness_factors(two)[[0, 4, 5, 9, 10]].tolist() == [0.5, 0.4, 0.4, 0.8, 1.0]


def test_no_damage_leaves_the_parameters_and_the_beam_unchanged():
    p = paper()
    q = override(p, bridge__damage=[])
    assert q == p and q.bridge.damage == ()
    assert np.array_equal(beam.assemble(q.bridge)[1], beam.assemble(p.bridge)[1])


@pytest.mark.parametrize("bad, words", [
    ([zone(12, 11, 0.8)], "bridge.damage[0].to_m = 11: must be a number > 12"),
    ([zone(12, 31, 0.8)], "bridge.damage[0].to_m = 31: must be a number > 12 and <= 30"),
    ([zone(-1, 3, 0.8)], "bridge.damage[0].from_m = -1: must be a number >= 0"),
    ([zone(12, 12.1, 0.8)], "bridge.damage[0] = [12, 12.1]: must be a zone [from_m, to_m] that holds the centre"),
    ([zone(12, 14, 0)], "bridge.damage[0].stiffness_factor = 0: must be a number > 0 and <= 1"),
    ([zone(12, 14, 1.5)], "bridge.damage[0].stiffness_factor = 1.5: must be a number > 0 and <= 1"),
    ([{"from_m": 1, "to_m": 3}], "bridge.damage[0].stiffness_factor: missing key"),
    ("zone", "bridge.damage = 'zone': must be a list of zones"),
])
def test_bad_damage_is_named(bad, words):
    with pytest.raises(ParameterError) as e:
        override(paper(), bridge__damage=bad)
    assert words in str(e.value)


def test_cli_modes_honours_damage(capsys):
    arg = "bridge.damage=[{from_m: 0, to_m: 30, stiffness_factor: 0.64}]"
    assert cli.main(["modes", PAPER, "--json", "--set", arg]) == 0
    out = json.loads(capsys.readouterr().out)
    assert np.allclose(out["frequencies_hz"], 0.8 * beam.natural_frequencies(paper().bridge, 3), rtol=1e-10)


@pytest.mark.parametrize("cmd", ["modes", "simulate"])
def test_cli_bad_damage_one_line_exit_2_nothing_written(tmp_path, capsys, cmd):
    out = tmp_path / "run.npz"
    argv = [cmd, PAPER, "--set", "bridge.damage=[{from_m: 0, to_m: 3, stiffness_factor: 1.2}]"]
    if cmd == "simulate":
        argv += ["--out", str(out), "--duration", "1"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("vbi: error: ") and err.count("\n") == 1 and "stiffness_factor = 1.2" in err
    assert list(tmp_path.iterdir()) == []
