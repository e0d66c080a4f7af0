"""The sensor suite against its preset: noise, mean, sample rate, quantisation, bias walk, fusion."""

import dataclasses
import math

import numpy as np
import pytest

from xauv_mj import tasks
from xauv_mj.sensors import presets
from xauv_mj.sensors.presets import IDEAL, REALISTIC, SensorPreset, sensor_preset
from xauv_mj.sensors.suite import SensorSuite
from xauv_mj.vehicle.paper_model import f_u
from xauv_mj.vehicle.params import VehicleParams

_DT = 0.02  # s, the control timestep the task reads the sensors at


class _Truth:
    """A stand-in plant with the Physics read-outs: constant attitude, rates and fins, moving at (u, 0, w)."""

    def __init__(self, u=1.5, w=0.1, depth=10.0, pitch=0.05, q=0.01, fins=(0.1, -0.1, 0.1, -0.1)):
        self.t, self.u, self.w, self.depth, self.theta, self.q = 0.0, u, w, depth, pitch, q
        self.fins = np.array(fins)

    def time(self):
        return self.t

    def inertial_position(self):
        vx = self.u * math.cos(self.theta) + self.w * math.sin(self.theta)  # paper eq. (1)
        return np.array([vx * self.t, 0.0, self.depth])

    def attitude(self):
        return (0.0, self.theta, 0.0)

    def body_velocity(self):
        return np.array([self.u, 0.0, self.w, 0.0, self.q, 0.0])

    def fin_angles(self):
        return self.fins.copy()


def _series(preset, seconds, seed=0, **suite_kwargs):
    """Every read of ``seconds`` at the control rate, and the truth."""
    truth = _Truth()
    suite = SensorSuite(preset, np.random.RandomState(seed), free=False, **suite_kwargs)
    # the thrust that holds the stand-in's constant surge speed (paper eq. (3): u' = 0), which the
    # model-aided x filter takes as its input
    p = VehicleParams()
    thrust = -p.m_u * f_u(p, truth.theta, truth.u, truth.w, truth.q)
    out = []
    for k in range(round(seconds / _DT)):
        truth.t = k * _DT
        out.append(suite.read(truth))
        suite.command(thrust)
    return out, truth


def _samples(values):
    """The distinct held samples of a held series (a new sample differs from the last almost surely)."""
    values = np.asarray(values)
    keep = np.concatenate(([True], values[1:] != values[:-1]))
    return values[keep], int(keep.sum())


@pytest.fixture(scope="module")
def realistic_run():
    return _series(REALISTIC, 200.0)


@pytest.mark.parametrize(
    "key,index,truth,sigma,rate",
    [
        ("pressure_depth", 0, 10.0, REALISTIC.depth_noise, REALISTIC.depth_rate),
        ("pitch", None, 0.05, REALISTIC.attitude_noise, REALISTIC.attitude_rate),
        ("dvl_velocity", 0, 1.5, REALISTIC.dvl_noise, REALISTIC.dvl_rate),
        ("dvl_velocity", 1, 0.1, REALISTIC.dvl_noise, REALISTIC.dvl_rate),
    ],
)
def test_sensor_mean_noise_and_rate_match_the_preset(realistic_run, key, index, truth, sigma, rate):
    reads, _ = realistic_run
    values = [float(r[key] if index is None else r[key][index]) for r in reads]
    samples, n = _samples(values)
    # 200 s at `rate` Hz; the first sample is at t = 0.
    assert n == pytest.approx(200.0 * rate, abs=1)
    # Mean within 4 standard errors; the standard deviation of n normal samples has a relative
    # standard error 1/sqrt(2n): 4 of them bound it (n >= 1000 here: within 9 %).
    assert samples.mean() == pytest.approx(truth, abs=4 * sigma / math.sqrt(n))
    assert samples.std() == pytest.approx(sigma, rel=4 / math.sqrt(2 * n))


def test_fin_encoders_are_quantised_and_noisy(realistic_run):
    reads, _ = realistic_run
    fins = np.array([r["fin_angles"] for r in reads])
    steps = fins / REALISTIC.fin_quantum
    assert np.allclose(steps, np.round(steps), atol=1e-9)  # multiples of the resolution
    # quantisation (uniform, q^2/12) adds to the noise variance
    expected = math.sqrt(REALISTIC.fin_noise**2 + REALISTIC.fin_quantum**2 / 12)
    assert fins[:, 0].std() == pytest.approx(expected, rel=0.1)  # 10000 reads: about 3 % error
    assert fins[:, 0].mean() == pytest.approx(0.1, abs=REALISTIC.fin_quantum)


def test_gyro_bias_walks_with_the_preset_density():
    preset = dataclasses.replace(IDEAL, name="walk", gyro_bias_walk=1e-3)
    reads, truth = _series(preset, 400.0)
    bias = np.array([float(r["pitch_rate"]) for r in reads]) - truth.q
    per_second = bias[:: round(1 / _DT)]
    increments = np.diff(per_second)  # 399 independent N(0, walk^2 * 1 s)
    # relative standard error of a standard deviation from 399 samples: 3.5 %; 4 of them
    assert increments.std() == pytest.approx(1e-3, rel=0.15)


def test_fused_position_beats_the_acoustic_fix(realistic_run):
    reads, _ = realistic_run
    x = np.array([float(r["position"][0]) for r in reads])
    t = np.arange(len(x)) * _DT
    truth = _Truth()
    true_x = (truth.u * math.cos(truth.theta) + truth.w * math.sin(truth.theta)) * t
    error = (x - true_x)[t >= 20.0]  # after the filter has converged
    # The DVL (0.026 m/s at 5 Hz) carries the position between 1 Hz fixes of 0.2 m: the fused
    # error is a fraction of the fix noise (measured 0.05 m rms).
    assert np.sqrt(np.mean(error**2)) < 0.5 * REALISTIC.fix_noise
    assert abs(error.mean()) < 0.1 * REALISTIC.fix_noise


def test_without_the_dvl_the_model_aided_x_filter_halves_the_error():
    """The DVL gone from the start: the surge model (sensors/model_aided.py), fed the thrust that
    holds the stand-in's speed, carries x between the 1 Hz fixes. Measured 6.2 cm rms after 20 s
    (seeds 0-2: 6.2-6.8 cm) against 12.4-12.9 cm for a constant-velocity filter and the fix's 20 cm;
    9 cm leaves room for other draws."""
    reads, truth = _series(REALISTIC, 200.0, dvl_outages=((0.0, math.inf),))
    x = np.array([float(r["position"][0]) for r in reads])
    t = np.arange(len(x)) * _DT
    true_x = (truth.u * math.cos(truth.theta) + truth.w * math.sin(truth.theta)) * t
    error = (x - true_x)[t >= 20.0]
    assert np.sqrt(np.mean(error**2)) < 0.09
    assert abs(error.mean()) < 0.1 * REALISTIC.fix_noise


def test_fused_depth_beats_the_pressure_sensor(realistic_run):
    reads, _ = realistic_run
    z = np.array([float(r["position"][1]) for r in reads])[1000:]  # after 20 s
    # the DVL's heave rate carries depth between the 10 Hz samples: measured 0.71 cm rms against
    # the sensor's 1 cm
    assert np.sqrt(np.mean((z - 10.0) ** 2)) < 0.8 * REALISTIC.depth_noise


def test_dvl_outage_clears_the_valid_flag_and_holds_the_last_velocity():
    reads, _ = _series(REALISTIC, 10.0, dvl_outages=((2.0, 3.0), (6.0, math.inf)))
    t = np.arange(len(reads)) * _DT
    valid = np.array([float(r["dvl_valid"]) for r in reads])
    assert np.array_equal(valid == 1.0, ((t < 2.0 - 1e-9) | (t >= 3.0 - 1e-9)) & (t < 6.0 - 1e-9))
    held = [r["dvl_velocity"][0] for r, ok in zip(reads, valid) if not ok]
    assert np.all(np.isfinite(held))


def test_same_seed_same_reads_other_seed_other_reads():
    a, _ = _series(REALISTIC, 2.0, seed=3)
    b, _ = _series(REALISTIC, 2.0, seed=3)
    c, _ = _series(REALISTIC, 2.0, seed=4)
    assert all(np.array_equal(x["position"], y["position"]) for x, y in zip(a, b))
    assert not all(np.array_equal(x["position"], y["position"]) for x, y in zip(a, c))


def test_ideal_preset_is_the_default_observation():
    default = tasks.load("mujoco", "nominal", task_kwargs={"time_limit": 0.1})
    ideal = tasks.load("mujoco", "nominal", task_kwargs={"time_limit": 0.1, "sensors": "ideal"})
    assert default.task.sensors is IDEAL and IDEAL.is_ideal and not REALISTIC.is_ideal
    a, b = default.reset(), ideal.reset()
    assert list(a.observation) == list(b.observation) and "dvl_valid" not in a.observation
    for _ in range(3):
        a, b = default.step(np.zeros(5) + 1.0), ideal.step(np.zeros(5) + 1.0)
        for key in a.observation:
            assert np.array_equal(a.observation[key], b.observation[key]), key


@pytest.mark.parametrize("plant", ["paper", "mujoco-6dof"])
def test_realistic_preset_runs_on_every_plant(plant):
    env = tasks.load(plant, "nominal", task_kwargs={"time_limit": 0.2, "sensors": "realistic"})
    ts = env.reset()
    while not ts.last():
        ts = env.step(np.array([2.0, 0.05, -0.05, 0.05, -0.05]))
    assert set(ts.observation) >= {
        "position",
        "pitch",
        "pitch_rate",
        "fin_angles",
        "dvl_velocity",
        "dvl_valid",
    }
    assert all(np.all(np.isfinite(v)) for v in ts.observation.values())


def test_bad_presets_are_refused_by_name():
    with pytest.raises(ValueError, match="'bogus'"):
        sensor_preset("bogus")
    with pytest.raises(ValueError, match="depth_noise must be >= 0, got -0.1"):
        SensorPreset("bad", depth_noise=-0.1)
    with pytest.raises(ValueError, match="dvl_rate"):
        SensorPreset("bad", dvl_rate=float("nan"))
    with pytest.raises(ValueError, match="'bogus'"):
        tasks.load("mujoco", "nominal", task_kwargs={"sensors": "bogus"})


@pytest.mark.parametrize(
    "argv,message",
    [
        (["run", "nominal", "--sensors", "bogus"], "'bogus'"),
        (["run", "fin_jam", "--fault-time", "200"], "fault time 200.0 s is outside the episode"),
        (
            ["run", "nominal", "--fault-time", "10"],
            "--fault-time applies to the tasks ['fin_jam', 'fin_runaway', 'fin_loss', 'thrust_loss',"
            " 'dvl_failure'] only, not to 'nominal'",
        ),
    ],
)
def test_cli_refuses_bad_sensor_and_fault_options_with_exit_2(argv, message, tmp_path, capsys):
    from xauv_mj import cli

    assert cli.main([*argv, "--out", str(tmp_path), "--no-progress"]) == 2
    assert message in capsys.readouterr().err


def test_scaled_noise_multiplies_every_noise_level_and_nothing_else():
    scaled = presets.scaled_noise("realistic", 0.1, servo_rate_limit=math.inf)
    for field in dataclasses.fields(presets.SensorPreset):
        base, got = getattr(presets.REALISTIC, field.name), getattr(scaled, field.name)
        if field.name in presets.NOISE_FIELDS:
            assert got == pytest.approx(0.1 * base, rel=1e-12)  # rounding of one product
        elif field.name == "servo_rate_limit":
            assert got == math.inf
        elif field.name != "name":
            assert got == base  # sample rates and the encoder's resolution are kept
    assert presets.scaled_noise("realistic", 1.0) == dataclasses.replace(
        presets.REALISTIC, name="realistic noise x1"
    )
    with pytest.raises(ValueError, match="-0.5"):
        presets.scaled_noise("realistic", -0.5)
    with pytest.raises(ValueError, match="nan"):
        presets.scaled_noise("realistic", math.nan)
