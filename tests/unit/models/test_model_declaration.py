"""The Modelica-style declaration layer and the registry."""

import casadi as ca
import numpy as np
import pytest

import cosim.models
from cosim.model import Model, ModelBuilder, ModelError, Variable


def _integrator():
    b = ModelBuilder("integ", "x' = k u")
    k = b.parameter("k", 2.0, "1/s", "gain")
    u = b.input("u", 0.0)
    b.state("x", 1.0, "m")
    b.der("x", k * u)
    b.output("y2", 3 * u, description="feedthrough")
    return b.build()


def test_builder_gives_functions_and_metadata():
    m = _integrator()
    assert m.states == ("x",) and m.inputs == ("u",) and m.params == ("k",) and m.outputs == ("x", "y2")
    assert float(m.f(m.x0, [1.5], m.p0)) == 3.0
    np.testing.assert_allclose(np.array(m.h([1.0], [2.0], m.p0)).ravel(), [1.0, 6.0])
    assert m.variables["k"].unit == "1/s"
    assert m.feedthrough.tolist() == [[False], [True]]


def test_builder_rejects_missing_der_and_duplicates():
    b = ModelBuilder("bad", "")
    b.state("x")
    with pytest.raises(ModelError, match="no der"):
        b.build()
    with pytest.raises(ModelError, match="twice"):
        b.state("x")


def test_builder_rejects_undeclared_symbols():
    b = ModelBuilder("bad", "")
    b.state("x")
    b.der("x", ca.SX.sym("stray"))
    with pytest.raises(ModelError, match="undeclared"):
        b.build()


def test_param_vector_by_name_with_near_miss():
    m = _integrator()
    assert m.param_vector({"k": 5}).tolist() == [5.0]
    with pytest.raises(ModelError, match="did you mean 'k'"):
        _integrator().param_vector({"kk": 1})


def test_registry_lists_models_and_suggests():
    names = cosim.models.names()
    for n in ("ddr_kinematic", "fsr_kinematic", "ddr_dynamic", "sync_kinematic_ddr", "sync_kinematic_fsr",
              "sync_dynamic_ddr", "skid_steer_kinematic", "ddr_one_motor_kinematic"):
        assert n in names
    with pytest.raises(KeyError, match="ddr_kinematic"):
        cosim.models.get("ddr_kinematc")
    rows = cosim.models.table()
    assert all(r["equations"] for r in rows)


def test_dae_builder_is_equivalent():
    m = cosim.models.get("ddr_dynamic")
    dae = m.dae
    assert list(dae.x()) == list(m.states) and list(dae.u()) == list(m.inputs) and list(dae.p()) == list(m.params)
    f = dae.create("f", ["x", "u", "p"], ["ode"])
    x, u = np.array([0.1, 0.2, 0.3, 0.4, 0.5]), np.array([0.3, -0.2])
    np.testing.assert_allclose(np.array(f(x, u, m.p0)).ravel(), np.array(m.f(x, u, m.p0)).ravel(), rtol=1e-14)
    assert dae.unit("T_R") == "N.m" and dae.start("I") == pytest.approx([0.125])


def test_from_functions_checks_sizes():
    m = _integrator()
    rebuilt = Model.from_functions("again", "", list(m.variables[n] for n in ("x", "u", "k")), m.f, m.h, m.outputs)
    assert rebuilt.states == ("x",)
    with pytest.raises(ModelError, match="takes"):
        Model.from_functions("bad", "", [Variable("x", "state", 0.0)], m.f, m.h, m.outputs)


def test_controllers_are_static():
    assert cosim.models.get("sync_kinematic_ddr").is_static
    assert not cosim.models.get("ddr_kinematic").is_static


def test_dae_states_have_exact_start_values():
    dae = cosim.models.get("ddr_kinematic").dae
    assert all(dae.initial(n) == "exact" for n in ("x", "y", "theta"))


def test_feedthrough_of_an_mx_model():
    x, u = ca.MX.sym("x"), ca.MX.sym("u", 2)
    h = ca.Function("h", [x, u, ca.MX(0, 1)], [ca.vertcat(x, u[1] ** 2)])
    f = ca.Function("f", [x, u, ca.MX(0, 1)], [u[0]])
    m = Model.from_functions("mx", "", [Variable("x", "state", 0.0), Variable("a", "input", 0.0),
                                        Variable("b", "input", 0.0)], f, h, ("x", "z"))
    assert m.feedthrough.tolist() == [[False, False], [False, True]]


def test_every_registered_model_describes_itself_in_a_complete_sentence():
    import re

    import cosim.models

    for name in cosim.models.names():
        d = cosim.models.get(name).description
        # a capital first letter, a final full stop, at least five words, no dangling preposition
        assert re.fullmatch(r"[A-Z][^\n]*[a-z0-9)]\.", d), f"{name}: {d!r}"
        assert len(d.split()) >= 5, f"{name}: {d!r}"
        assert d.split()[-1].rstrip(".") not in {"in", "for", "of", "with", "by", "to"}, f"{name}: {d!r}"
