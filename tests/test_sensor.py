"""The force/torque sensor model: exact first-order filter, sampling, delay, bias, seeded noise."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from wbc.sim.sensor import (
    FAULT_DROPOUT,
    FAULT_SPIKE,
    FAULT_STUCK,
    ForceTorqueSensor,
    SensorSpec,
    wrench_transform,
)

STEP = np.array([0.0, 0.0, -15.0, 0.2, -0.1, 0.05])  # [N, N m] (Solanes: F_z,ref = -15 N)


def run_samples(sensor, wrench, n_samples):
    """Feed a constant wrench; return the output at each controller sample (index 0 = reset)."""
    out = [sensor.measurement]
    while len(out) <= n_samples:
        if sensor.step(wrench):
            out.append(sensor.measurement)
    return np.array(out)


@pytest.mark.parametrize(
    ("cutoff_hz", "plant_dt", "rate_hz"),
    [(73.0, 1e-4, 1000.0), (2.0, 1e-3, 50.0), (73.0, 1e-3, 1000.0)],  # [Hz], [s], [Hz]
)
def test_step_response_is_the_exact_first_order_lag(cutoff_hz, plant_dt, rate_hz):
    sensor = ForceTorqueSensor(SensorSpec(cutoff_hz=cutoff_hz), plant_dt, rate_hz)
    sensor.reset()
    tau = 1.0 / (2.0 * math.pi * cutoff_hz)
    assert sensor.tau == pytest.approx(tau)
    assert sensor.alpha == pytest.approx(1.0 - math.exp(-plant_dt / tau))
    out = run_samples(sensor, STEP, 40)
    t = np.arange(out.shape[0]) / rate_hz
    expected = np.outer(1.0 - np.exp(-t / tau), STEP)  # exact at every sample (zero-order hold)
    np.testing.assert_allclose(out, expected, rtol=1e-10, atol=1e-12)
    # 63.2 % is first reached within one controller sample after tau
    fraction = out[:, 2] / STEP[2]
    first = np.argmax(fraction >= 1.0 - math.exp(-1.0))
    assert tau <= t[first] < tau + 1.0 / rate_hz
    assert sensor.time == pytest.approx(40 / rate_hz)


def test_output_is_sampled_at_the_controller_rate():
    sensor = ForceTorqueSensor(
        SensorSpec(cutoff_hz=None), 1e-3, 50.0
    )  # Solanes: 50 Hz, 1 kHz plant
    sensor.reset()
    assert sensor.steps_per_sample == 20 and sensor.sample_period == pytest.approx(0.02)
    for k in range(1, 41):
        new = sensor.step(np.full(6, float(k)))
        assert new == (k % 20 == 0)
        expected = 20.0 * (k // 20)  # the last sampled input (no filter)
        np.testing.assert_array_equal(sensor.measurement, np.full(6, expected))
    np.testing.assert_array_equal(sensor.filtered, np.full(6, 40.0))
    np.testing.assert_array_equal(sensor.true_wrench, np.full(6, 40.0))
    assert sensor.n_samples == 2


@pytest.mark.parametrize("delay", [1, 3])
def test_delay_shifts_the_output_by_whole_samples(delay):
    spec = dict(cutoff_hz=73.0, noise_std_force=0.0)
    rng = np.random.default_rng(7)
    inputs = rng.normal(size=(400, 6))
    outs = []
    for d in (0, delay):
        sensor = ForceTorqueSensor(SensorSpec(**spec, delay_samples=d), 1e-3, 100.0)
        sensor.reset(initial_wrench=np.ones(6))
        seq = [sensor.measurement]
        for u in inputs:
            if sensor.step(u):
                seq.append(sensor.measurement)
        outs.append(np.array(seq))
    undelayed, delayed = outs
    np.testing.assert_array_equal(delayed[delay:], undelayed[:-delay])
    np.testing.assert_array_equal(delayed[:delay], np.ones((delay, 6)))  # the initial state


def test_bias_is_added_to_the_output():
    bias = [0.5, -0.2, 1.0, 0.01, 0.02, -0.03]
    sensor = ForceTorqueSensor(SensorSpec(bias=bias), 1e-3, 50.0)
    np.testing.assert_allclose(sensor.reset(), bias)  # output at reset: zero wrench + bias
    out = run_samples(sensor, STEP, 25)  # 0.5 s = 230 tau: settled
    np.testing.assert_allclose(out[-1], STEP + bias, rtol=1e-12)
    np.testing.assert_allclose(sensor.filtered, STEP, rtol=1e-12)  # bias not in the filter state


def test_noise_is_seeded_and_reproducible():
    spec = SensorSpec(noise_std_force=0.3, noise_std_torque=0.004, seed=11)
    sensor = ForceTorqueSensor(spec, 1e-3, 1000.0)
    sensor.reset(seed=5)
    a = run_samples(sensor, STEP, 3000)
    sensor.reset(seed=5)
    b = run_samples(sensor, STEP, 3000)
    np.testing.assert_array_equal(a, b)
    again = ForceTorqueSensor(spec, 1e-3, 1000.0)
    again.reset(seed=5)
    np.testing.assert_array_equal(run_samples(again, STEP, 3000), a)  # a fresh sensor too
    sensor.reset(seed=6)
    assert not np.array_equal(run_samples(sensor, STEP, 3000), a)
    sensor.reset()  # no seed: the spec's
    c = run_samples(sensor, STEP, 10)
    sensor.reset(seed=11)
    np.testing.assert_array_equal(run_samples(sensor, STEP, 10), c)
    # the statistics: zero mean, the given std (3000 samples: std error ~1.3 %)
    settled = a[200:] - STEP
    np.testing.assert_allclose(settled.std(axis=0), [0.3] * 3 + [0.004] * 3, rtol=0.06)
    assert np.all(np.abs(settled.mean(axis=0)) < 4 * np.array([0.3] * 3 + [0.004] * 3) / 50)


def test_bad_specs_raise_validation_errors_with_clear_messages():
    with pytest.raises(ValidationError, match="cutoff_hz\n  Input should be greater than 0"):
        SensorSpec(cutoff_hz=-73.0)
    with pytest.raises(ValidationError, match=r"bias must have 6 values \[Fx, Fy, Fz in N"):
        SensorSpec(bias=[0.0] * 5)
    with pytest.raises(ValidationError, match="delay_samples\n  Input should be greater than"):
        SensorSpec(delay_samples=-1)
    with pytest.raises(ValidationError, match="delay_samples\n  Input should be a valid integer"):
        SensorSpec(delay_samples=1.5)
    with pytest.raises(ValidationError, match="noise_std_force\n  Input should be greater than"):
        SensorSpec(noise_std_force=-0.1)
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        SensorSpec(cutoff=73.0)


def test_bad_construction_and_use_raise():
    with pytest.raises(ValueError, match=r"must be a whole number of plant steps"):
        ForceTorqueSensor(None, 1.5e-3, 50.0)
    with pytest.raises(ValueError, match="the plant step must be a positive time"):
        ForceTorqueSensor(None, 0.0, 50.0)
    sensor = ForceTorqueSensor({"cutoff_hz": 73.0}, 1e-3, 50.0)
    with pytest.raises(RuntimeError, match="before reset"):
        sensor.step(STEP)
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        sensor.reset(initial_wrench=np.zeros(3))


def test_wrench_transform_moves_a_point_force_consistently():
    rng = np.random.default_rng(2)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R_a_to_b = q * np.sign(np.linalg.det(q))  # a proper rotation
    p_a_in_b = np.array([0.1, -0.3, 0.25])
    force_a = np.array([1.0, -2.0, 3.0])
    point_a = np.array([0.02, 0.05, -0.01])  # where the force acts, in frame a
    wrench_a = np.concatenate([force_a, np.cross(point_a, force_a)])
    wrench_b = wrench_transform(R_a_to_b, p_a_in_b, wrench_a)
    force_b = R_a_to_b @ force_a
    point_b = p_a_in_b + R_a_to_b @ point_a
    np.testing.assert_allclose(wrench_b, np.concatenate([force_b, np.cross(point_b, force_b)]))
    back = wrench_transform(R_a_to_b.T, -R_a_to_b.T @ p_a_in_b, wrench_b)
    np.testing.assert_allclose(back, wrench_a, atol=1e-15)
    batch = wrench_transform(R_a_to_b, p_a_in_b, np.stack([wrench_a, 2 * wrench_a]))
    np.testing.assert_allclose(batch, [wrench_b, 2 * wrench_b])


# -- faults ------------------------------------------------------------------------------------
def _fault_run(faults, n_samples=100, seed=3, wrench=STEP, **spec):
    """Outputs and fault flags of a noisy sensor sampled at 100 Hz, index 0 = reset."""
    spec = dict(cutoff_hz=None, noise_std_force=0.2, noise_std_torque=0.002, **spec)
    sensor = ForceTorqueSensor(SensorSpec(**spec, faults=faults), 1e-2, 100.0)
    out, flags = [sensor.reset(seed=seed)], [sensor.fault_flags]
    while len(out) <= n_samples:
        if sensor.step(wrench):
            out.append(sensor.measurement)
            flags.append(sensor.fault_flags)
    return np.array(out), np.array(flags)


def test_no_faults_is_the_sensor_without_faults():
    a, flags = _fault_run({})
    b, _ = _fault_run({"dropout": None, "stuck": None, "spikes": None})
    np.testing.assert_array_equal(a, b)
    assert not flags.any()
    assert ForceTorqueSensor(SensorSpec(), 1e-3, 100.0).columns() == []


def test_a_stuck_sensor_repeats_one_reading_from_its_start():
    clean, _ = _fault_run({})
    out, flags = _fault_run({"stuck": {"start": 0.25, "duration": 0.2}})  # [s]
    k0, k1 = 25, 45  # samples at 100 Hz
    np.testing.assert_array_equal(out[:k0], clean[:k0])
    np.testing.assert_array_equal(out[k0:k1], np.tile(clean[k0], (k1 - k0, 1)))  # frozen, noise too
    np.testing.assert_array_equal(out[k1:], clean[k1:])  # back to life, the noise stream intact
    assert np.all(flags[k0:k1] == FAULT_STUCK) and not flags[:k0].any() and not flags[k1:].any()


@pytest.mark.parametrize("reading", ["nan", "hold", "zero"])
def test_a_dropout_reports_what_the_driver_reports(reading):
    clean, _ = _fault_run({})
    out, flags = _fault_run({"dropout": {"start": 0.1, "duration": 0.05, "reading": reading}})
    lost = slice(10, 15)
    expected = {"nan": np.full((5, 6), np.nan), "zero": np.zeros((5, 6)),
                "hold": np.tile(clean[9], (5, 1))}[reading]  # fmt: skip
    np.testing.assert_array_equal(out[lost], expected)
    np.testing.assert_array_equal(
        np.delete(out, np.s_[10:15], 0), np.delete(clean, np.s_[10:15], 0)
    )
    assert np.all(flags[lost] == FAULT_DROPOUT) and np.count_nonzero(flags) == 5


def test_spikes_have_the_declared_rate_and_amplitude_and_follow_the_seed():
    rate, amplitude, n = 10.0, 80.0, 5000  # [1/s], [N], samples at 100 Hz (50 s)
    faults = {"spikes": {"rate": rate, "amplitude": amplitude}}
    clean, _ = _fault_run({}, n)
    out, flags = _fault_run(faults, n)
    spiked = flags == FAULT_SPIKE
    # one force axis of a spiked sample moves by exactly +-amplitude; the rest is untouched
    diff = out - clean
    np.testing.assert_array_equal(diff[~spiked], 0.0)
    np.testing.assert_allclose(np.abs(diff[spiked]).max(axis=1), amplitude, rtol=1e-12)
    assert np.all(np.count_nonzero(diff[spiked], axis=1) == 1)
    assert not np.any(diff[spiked][:, 3:])
    # count: binomial with p = 1 - exp(-rate T_s) per sample; mean 476, std 21
    p = 1.0 - math.exp(-rate * 0.01)
    assert abs(spiked.sum() - n * p) < 4 * math.sqrt(n * p * (1 - p))
    # the seed of the reset (the scenario's) decides them
    again, _ = _fault_run(faults, n)
    np.testing.assert_array_equal(again, out)
    _, other_flags = _fault_run(faults, n, seed=4)
    assert not np.array_equal(other_flags, flags)


def test_bad_faults_are_refused_with_the_place():
    with pytest.raises(ValidationError, match=r"faults.spikes.rate\n  Input should be greater"):
        SensorSpec(faults={"spikes": {"rate": -1.0, "amplitude": 10.0}})
    with pytest.raises(ValidationError, match=r"faults.dropout.reading\n  Input should be 'nan'"):
        SensorSpec(faults={"dropout": {"start": 0.0, "duration": 1.0, "reading": "last"}})
    with pytest.raises(ValidationError, match=r"faults.stuck.begin\n  Extra inputs"):
        SensorSpec(faults={"stuck": {"begin": 1.0}})
