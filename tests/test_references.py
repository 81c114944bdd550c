"""References: positions, rates and accelerations consistent; Gierlak (A18), (A20)-(A27)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

from wbc.control.references import (
    Circle,
    ReferenceSpec,
    SigmoidCircle,
    SigmoidForce,
    build_reference,
    sigmoid_pulse,
)

H = 1e-5  # [s] finite-difference step
ADAPTER = TypeAdapter(ReferenceSpec)
HOME = np.array([0.4, 0.0, 0.3, math.pi, 0.0, 0.0])


def table_a2_circle() -> SigmoidCircle:
    return build_reference(ADAPTER.validate_python({"type": "sigmoid_circle"}), HOME)


def table_a2_force() -> SigmoidForce:
    return build_reference(ADAPTER.validate_python({"type": "sigmoid_force"}), HOME)


def central(f, t: float) -> np.ndarray:
    return (np.asarray(f(t + H)) - np.asarray(f(t - H))) / (2 * H)


TIMES = [0.5, 4.0, 5.0, 5.3, 7.0, 30.0, 66.8, 67.0, 68.5]


@pytest.mark.parametrize("t", TIMES)
def test_sigmoid_force_derivatives_are_consistent(t):
    ref = table_a2_force()
    _, fd, fdd = ref.evaluate(t)
    assert fd == pytest.approx(central(lambda s: ref.evaluate(s)[0], t), abs=1e-6)
    assert fdd == pytest.approx(central(lambda s: ref.evaluate(s)[1], t), abs=1e-5)


def test_sigmoid_force_is_a18_with_its_bounds():
    ref = table_a2_force()  # F_end max = 10 N, w_n = 5 1/s, t_ns = 5 s, t_nk = 67 s
    t = np.linspace(0.0, 70.0, 7001)
    values = np.array([ref.evaluate(s) for s in t])
    f, fd, fdd = values.T
    assert np.all(f >= 0.0) and np.all(f <= 10.0)  # 0 <= F_end <= F_end max
    assert np.max(np.abs(fd)) <= 10.0 * 5.0  # |F'| <= F_max w_n (the paper's bound)
    assert np.max(np.abs(fdd)) <= 10.0 * 5.0**2  # |F''| <= F_max w_n^2
    assert ref.evaluate(5.0)[0] == pytest.approx(5.0, abs=1e-12)  # half way at t_ns
    assert ref.evaluate(67.0)[0] == pytest.approx(5.0, abs=1e-12)
    assert ref.evaluate(36.0)[0] == pytest.approx(10.0, abs=1e-12)
    assert ref.evaluate(0.0)[0] == pytest.approx(10.0 / (1.0 + math.exp(25.0)), rel=1e-12)


def test_sigmoid_pulse_integral():
    t = np.linspace(0.0, 70.0, 70001)
    y = np.array([sigmoid_pulse(s, 0.01, 5.0, 5.0, 67.0)[0] for s in t])
    trapezoid = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])
    integral = np.array([sigmoid_pulse(s, 0.01, 5.0, 5.0, 67.0)[3] for s in t])
    np.testing.assert_allclose(integral, trapezoid, atol=1e-9)
    assert integral[-1] == pytest.approx(0.01 * (67.0 - 5.0), rel=1e-9)  # length of the path
    # no overflow far from the ramps
    assert sigmoid_pulse(1e4, 1.0, 5.0, 5.0, 67.0)[0] == 0.0


@pytest.mark.parametrize("t", TIMES)
@pytest.mark.parametrize("clockwise", [False, True])
def test_sigmoid_circle_rates_are_consistent(t, clockwise):
    ref = SigmoidCircle((0.3371, 0.0), 0.1, 0.19, -math.pi / 2, 0.01, 5.0, 5.0, 67.0, clockwise)
    _, pd, pdd = ref.evaluate(t)
    np.testing.assert_allclose(pd, central(lambda s: ref.evaluate(s)[0], t), atol=1e-9)
    np.testing.assert_allclose(pdd, central(lambda s: ref.evaluate(s)[1], t), atol=1e-8)


def test_sigmoid_circle_is_a20_to_a27():
    ref = table_a2_circle()
    x_o, radius, w = 0.3371, 0.1, 0.19
    p0 = ref.evaluate(0.0)[0]
    np.testing.assert_allclose(p0[:3], [0.3371, -0.1, 0.19], atol=1e-12)  # c_tau(0), w
    np.testing.assert_allclose(p0[3:], HOME[3:])  # orientation of the home pose
    for t in np.linspace(0.0, 70.0, 141):
        p, pd, pdd = ref.evaluate(t)
        assert (p[0] - x_o) ** 2 + p[1] ** 2 == pytest.approx(radius**2, abs=1e-14)  # (A20)
        assert p[2] == w and pd[2] == 0.0 and pdd[2] == 0.0  # (A21), (A24)
        assert 2 * (p[0] - x_o) * pd[0] + 2 * p[1] * pd[1] == pytest.approx(0.0, abs=1e-15)
        speed = sigmoid_pulse(t, 0.01, 5.0, 5.0, 67.0)[0]
        assert math.hypot(pd[0], pd[1]) == pytest.approx(speed, abs=1e-15)  # (A25), (A27)
    # counter-clockwise from the bottom of the circle: the path starts along +x (A26)
    assert ref.evaluate(6.0)[1][0] > 0.0


def test_circle_rates_are_consistent():
    ref = Circle([0.3, 0.0, 0.4], 0.08, 10.0, [math.pi, 0.0, 0.0], 0.0, 1.0)
    for t in (0.3, 0.7, 2.0, 9.0):
        np.testing.assert_allclose(
            ref.evaluate(t)[1], central(lambda s: ref.evaluate(s)[0], t), atol=1e-8
        )
        np.testing.assert_allclose(
            ref.evaluate(t)[2], central(lambda s: ref.evaluate(s)[1], t), atol=1e-6
        )


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"type": "sigmoid_circle", "start": [0.3, 0.0]}, "not on the circle of radius 0.1 m"),
        ({"type": "sigmoid_circle", "start_time": 10.0, "stop_time": 5.0}, "must be after"),
        ({"type": "sigmoid_circle", "radius": -0.1}, "greater than 0"),
        ({"type": "sigmoid_force", "rise_time": 67.0, "fall_time": 5.0}, "must be after"),
        ({"type": "sigmoid_force", "rate": 0.0}, "greater than 0"),
        ({"type": "sigmoid_forc"}, "sigmoid_force"),
    ],
)
def test_bad_reference_specs_are_refused_with_the_cause(spec, message):
    with pytest.raises(ValidationError, match=message):
        ADAPTER.validate_python(spec)
