"""Random signals and the disturbance types they drive: each produces what it claims."""

import mujoco
import numpy as np
import pytest

from fuzzy_sm.plants import load
from fuzzy_sm.sim.disturbances import DisturbanceSet, JointTorque
from fuzzy_sm.sim.signals import RandomSteps, WhiteNoise

DT = 1e-3


def sample(signal, steps, start=0):
    signal.prepare(DT)
    signal.reset()
    return np.array([signal.value(k, k * DT, {}) for k in range(start, start + steps)])


def test_random_steps_are_uniform_and_held_for_their_period():
    values = sample(RandomSteps(np.random.SeedSequence(0), -7, 0, 0.005), 50_000)
    blocks = values.reshape(-1, 5)
    assert np.all(blocks == blocks[:, :1])  # held for 5 steps, the first draw at the first step
    draws = blocks[:, 0]
    assert np.all((draws >= -7) & (draws < 0))
    assert np.mean(draws) == pytest.approx(-3.5, abs=0.1) and np.var(draws) == pytest.approx(49 / 12, rel=0.05)
    assert np.count_nonzero(np.diff(draws)) == len(draws) - 1


def test_random_signals_are_deterministic_per_seed():
    a = sample(RandomSteps(np.random.SeedSequence(4), 0, 1, DT), 100)
    np.testing.assert_array_equal(a, sample(RandomSteps(np.random.SeedSequence(4), 0, 1, DT), 100))
    assert not np.array_equal(a, sample(RandomSteps(np.random.SeedSequence(5), 0, 1, DT), 100))


def test_a_period_must_be_whole_time_steps():
    with pytest.raises(ValueError, match="whole number of time steps"):
        RandomSteps(np.random.SeedSequence(0), 0, 1, 0.0015).prepare(DT)


def psd_at_low_frequency(x, dt, segment=4096, below=None):
    """Two-sided power spectral density, averaged over segments and over frequencies below ``below``."""
    segments = x[: len(x) // segment * segment].reshape(-1, segment)
    spectrum = np.mean(np.abs(np.fft.rfft(segments - segments.mean(axis=1, keepdims=True), axis=1)) ** 2, axis=0)
    spectrum *= dt / segment
    frequencies = np.fft.rfftfreq(segment, dt)
    return float(np.mean(spectrum[(frequencies > 0) & (frequencies < below)]))


def test_band_limited_white_noise_has_its_power_and_bandwidth():
    noise = WhiteNoise.from_power(np.random.SeedSequence(1), power=0.5, bandwidth=25.0)
    assert noise.period == pytest.approx(0.02)  # 1 / (2 B)
    values = sample(noise, 400_000)
    assert np.var(values) == pytest.approx(0.5 / 0.02, rel=0.05)  # power / sample time
    assert np.all(values.reshape(-1, 20) == values.reshape(-1, 20)[:, :1])
    assert psd_at_low_frequency(values, DT, below=5.0) == pytest.approx(0.5, rel=0.1)


def test_joint_torque_noise_reaches_the_arm_as_exactly_that_generalized_force():
    model, plant, _ = load("two_link_arm")
    model.opt.timestep = DT
    noise = WhiteNoise.from_power(np.random.SeedSequence(2), power=2.0, bandwidth=50.0)
    steps = RandomSteps(np.random.SeedSequence(3), -7, 0, DT)
    dset = DisturbanceSet(model, plant, [JointTorque({0: noise, 1: steps}, {0: "j1", 1: "j2"}, name="load")], DT)
    dset.reset()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    received, logged = [], []
    for k in range(100_000):
        if k % 1000 == 0:  # now and then another configuration: the wrenches must not care
            data.qpos[:] = rng.uniform(-np.pi, np.pi, 2)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
        logged.append(dset.apply(k, k * DT, np.zeros(4), data.qpos, data).copy())
        total = np.zeros(2)
        for body in (1, 2):
            mujoco.mj_applyFT(model, data, data.xfrc_applied[body, :3], data.xfrc_applied[body, 3:],
                              data.xipos[body], body, total)
        received.append(total)
    received, logged = np.array(received), np.array(logged)
    assert dset.log_names == ("load_j1", "load_j2")
    np.testing.assert_allclose(received, logged, atol=1e-12)
    assert psd_at_low_frequency(received[:, 0], DT, below=10.0) == pytest.approx(2.0, rel=0.1)
    assert received[:, 1].min() >= -7 and received[:, 1].max() < 0
