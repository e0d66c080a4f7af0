"""MuJoCo planar model vs the paper's ODE (eqs. (1)-(4), RK4) under the same open-loop inputs.

The MuJoCo side uses ideal fins and ``paper_coupling=True`` so that it is eq. (2) exactly; then
only the integrators differ. Inputs are held over 0.02 s control steps on both sides. Largest
errors over 60 s measured at the default 0.005 s: constant thrust 4.8e-6 m / 1.3e-4 deg, fin steps
1.1e-5 m / 1.2e-4 deg, zig-zag 1.2e-4 m / 9.9e-4 deg, case 2 1.5e-4 m / 6.9e-4 deg; each falls
about fourfold per halving of dt (second order).
"""

import math

import numpy as np
import pytest

from xauv_mj.vehicle.disturbances import case2, no_disturbance
from xauv_mj.vehicle.paper_model import PaperModel, simulate
from xauv_mj.vehicle.params import VehicleParams
from xauv_mj.vehicle.physics import load_physics

XML_TIMESTEP = load_physics("planar").timestep()  # (Seconds) models/xauv.xml's physics step

DEG = math.pi / 180
CONTROL_DT = 0.02  # s, the project's control step
T_FINAL = 60.0  # s
PITCH_MODE = np.array([-1.0, 1.0, -1.0, 1.0])  # pure heave + pitch (Table 1's signs)


def constant_thrust(t, state):
    return 3.0, [0.0, 0.0, 0.0, 0.0]


def fin_steps(t, state):
    delta = 5 * DEG if 10.0 <= t < 30.0 else (-5 * DEG if t >= 30.0 else 0.0)
    return 4.0, list(PITCH_MODE * delta)


def zigzag(t, state):
    return 4.0, list(PITCH_MODE * (8 * DEG if int(t // 6.0) % 2 == 0 else -8 * DEG))


CASES = {
    "constant thrust": (constant_thrust, no_disturbance, [0.0, 10.0, 0.0, 1.0, 0.0, 0.0]),
    "fin steps": (fin_steps, no_disturbance, [0.0, 10.0, 0.0, 1.2, 0.0, 0.0]),
    "zig-zag": (zigzag, no_disturbance, [0.0, 10.0, 0.0, 1.2, 0.0, 0.0]),
    "disturbance case 2": (fin_steps, case2, [0.0, 10.0, 0.0, 1.2, 0.0, 0.0]),
}


def run_mujoco(inputs, disturbance, state0, timestep, paper_coupling=True):
    ph = load_physics(
        "planar", timestep=timestep, disturbance=disturbance, ideal_fins=True, paper_coupling=paper_coupling
    )
    ph.set_planar_state(state0)
    n_sub = int(round(CONTROL_DT / timestep))
    out = [ph.planar_state()]
    for k in range(int(round(T_FINAL / CONTROL_DT))):
        thrust, fins = inputs(k * CONTROL_DT, out[-1])
        ph.set_control([thrust, *fins])
        ph.step(n_sub)
        out.append(ph.planar_state())
    assert ph.data.warning.number.sum() == 0
    return np.array(out)


_REFERENCE = {}


def reference(name):
    """The paper ODE with RK4 at the control step (its own error is below 1e-6 m, checked once
    against RK4 at 0.005 s), cached per case."""
    if name not in _REFERENCE:
        inputs, disturbance, state0 = CASES[name]
        _REFERENCE[name] = simulate(
            PaperModel(VehicleParams(), disturbance), state0, inputs, T_FINAL, CONTROL_DT
        ).states
    return _REFERENCE[name]


def errors(states, ref):
    """Largest position error (m) and pitch error (deg) over the run."""
    e = states - ref
    return float(np.max(np.hypot(e[:, 0], e[:, 1]))), float(np.degrees(np.max(np.abs(e[:, 2]))))


@pytest.mark.parametrize("name", list(CASES))
def test_matches_paper_model(name):
    inputs, disturbance, state0 = CASES[name]
    ref = reference(name)
    pos, pitch = errors(run_mujoco(inputs, disturbance, state0, XML_TIMESTEP), ref)
    # The tolerance.
    assert pos <= 0.01 and pitch <= 0.2
    # Regression bound, 5x the values measured when this test was written (module docstring).
    assert pos <= 6e-4 and pitch <= 5e-3
    # Each run moves tens of metres: the comparison is not trivially satisfied.
    assert abs(ref[-1, 0] - ref[0, 0]) > 30.0


@pytest.mark.parametrize("name", ["zig-zag", "disturbance case 2"])
def test_difference_shrinks_with_timestep(name):
    inputs, disturbance, state0 = CASES[name]
    ref = reference(name)
    e = [errors(run_mujoco(inputs, disturbance, state0, dt), ref) for dt in (0.005, 0.0025)]
    # Second order: halving dt should divide the error by about 4; require at least 3.
    assert e[1][0] < e[0][0] / 3.0
    assert e[1][1] < e[0][1] / 3.0


def test_reference_is_converged():
    inputs, disturbance, state0 = CASES["disturbance case 2"]
    fine = simulate(
        PaperModel(VehicleParams(), disturbance),
        state0,
        lambda t, s: inputs(math.floor(t / CONTROL_DT + 1e-9) * CONTROL_DT, s),
        T_FINAL,
        0.005,
    ).states[::4]
    pos, pitch = errors(reference("disturbance case 2"), fine)
    assert pos < 1e-5 and pitch < 1e-4


def test_rigid_coupling_effect_is_measured():
    """MuJoCo's physical rigid body (m z_g couplings, erratum 9) departs from eq. (2) measurably.

    Measured for the zig-zag: 0.25 m and 2.1 deg over 60 s (the paper's model is the one with
    the couplings removed).
    """
    inputs, disturbance, state0 = CASES["zig-zag"]
    pos, pitch = errors(
        run_mujoco(inputs, disturbance, state0, XML_TIMESTEP, paper_coupling=False), reference("zig-zag")
    )
    assert 0.05 < pos < 1.0 and 0.5 < pitch < 5.0
