# SPDX-License-Identifier: MIT
"""The core bindings against independent computations and the C++ conventions."""
import copy
import math
import pickle

import numpy as np
import pytest

import dualmotor as dm

KGF = 9.80665


def test_capabilities_reproduce_the_paper_table():
    c = dm.capabilities(dm.prototype_params())
    assert abs(c.hf_max_force / KGF - 318) <= 0.5
    assert abs(c.hs_nominal_force / KGF - 59) <= 0.5
    assert abs(c.hs_reflected_inertia - 5.1) <= 0.05
    assert abs(c.hf_reflected_inertia - 3427) <= 0.5


def test_kinematics_vectorised_and_nullspace():
    k = dm.Kinematics(dm.prototype_params())
    rng = np.random.default_rng(7)
    w1 = rng.uniform(-500, 500, 1000)
    w2 = rng.uniform(-300, 300, 1000)
    v0 = k.output_speed(w1, w2)
    np.testing.assert_allclose(v0, 0.04 * (w1 / 600 + w2 / 18), rtol=1e-14, atol=1e-15)
    d1, d2 = k.nullspace()
    np.testing.assert_allclose(k.output_speed(w1 + 3 * d1, w2 + 3 * d2), v0, atol=1e-12)
    np.testing.assert_allclose(k.w2_from(v0, w1), w2, atol=1e-9)


def test_dynamics_energy_matches_bodies():
    p = dm.prototype_params()
    d = dm.Dynamics(p, mass=2.0)
    q = np.array([0.3, 120.0])
    w2 = p.R2 * (q[0] / p.r - q[1] / p.R1)
    expected = 0.5 * 2.0 * q[0] ** 2 + 0.5 * p.em1.inertia * q[1] ** 2 + 0.5 * p.em2.inertia * w2**2
    assert d.kinetic_energy(q) == pytest.approx(expected, rel=1e-12)
    assert np.allclose(d.D, d.D.T)
    assert d.H.shape == (2, 2) and d.B.shape == (2, 3)


def test_params_dict_and_pickle_round_trip():
    p = dm.prototype_params()
    d = p.to_dict()
    assert d["em1"]["gearbox_ratio"] == 66
    q = dm.ActuatorParams.from_dict(d)
    assert q == p
    assert pickle.loads(pickle.dumps(p)) == p
    assert copy.deepcopy(p) == p
    r = dm.ActuatorParams(R1=500, em2={"inertia": 3e-5})
    assert r.R1 == 500 and r.em2.inertia == 3e-5
    assert "R1=500" in repr(r)


def test_invalid_parameters_raise_value_error_naming_the_field():
    p = dm.prototype_params()
    p.R2 = -18.0
    p.brake.static_ratio = 0.5
    msgs = p.validate()
    assert any("actuator.R2 = -18 is outside the valid range (0, 10000]" in m for m in msgs)
    with pytest.raises(ValueError, match=r"actuator\.R2"):
        dm.capabilities(p)
    with pytest.raises(ValueError, match=r"static_ratio"):
        p.check()


def test_wrong_types_and_unknown_fields_raise_type_error():
    with pytest.raises(TypeError):
        dm.ActuatorParams(R1="six hundred")
    with pytest.raises(TypeError, match="unknown field 'R3'"):
        dm.ActuatorParams(R3=1.0)
    with pytest.raises(TypeError):
        dm.Kinematics("not params")


def test_nan_parameters_are_reported_not_crashing():
    p = dm.prototype_params()
    p.r = math.nan
    with pytest.raises(ValueError, match="actuator.r = nan"):
        dm.Dynamics(p)
