"""The MJCF vehicle: names, limits, mass properties (Table 1), fins, sensors, keyframes, both variants."""

import math

import mujoco
import numpy as np
import pytest

from xauv_mj.vehicle import frames
from xauv_mj.vehicle.hull_mesh import write_obj
from xauv_mj.vehicle.params import FinGeometry, HullGeometry, LateralParams, VehicleParams
from xauv_mj.vehicle.physics import (
    ACTUATOR_NAMES,
    FIN_NAMES,
    KEYFRAME,
    build_spec,
    load_physics,
    model_dir,
    scene_path,
)

P = VehicleParams()
L = LateralParams()
F = FinGeometry()
R_ROOT = 0.046  # (Meters) fin root radius on the hull, Prestero 2001 (docs/vehicle.md)
DEG = math.pi / 180


@pytest.fixture(scope="module")
def free():
    return load_physics("free")


@pytest.fixture(scope="module")
def planar():
    return load_physics("planar")


def _full_M(ph):
    m, d = ph.model.ptr, ph.data.ptr
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M


def test_files_and_habits():
    vehicle = (model_dir() / "xauv.xml").read_text()
    scene = scene_path().read_text()
    assert '<include file="xauv.xml"/>' in scene
    assert 'autolimits="true"' in vehicle
    assert "<default class=" in vehicle
    hull_mesh = model_dir() / "assets" / "hull.obj"
    assert 0 < hull_mesh.stat().st_size < 1_000_000


def test_every_element_is_named(free):
    m = free.model.ptr
    for objtype, n in [
        (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        (mujoco.mjtObj.mjOBJ_CAMERA, m.ncam),
        (mujoco.mjtObj.mjOBJ_LIGHT, m.nlight),
    ]:
        start = 1 if objtype == mujoco.mjtObj.mjOBJ_BODY else 0  # body 0 is the world
        for i in range(start, n):
            assert mujoco.mj_id2name(m, objtype, i), (objtype, i)


@pytest.mark.parametrize("variant", ["planar", "free"])
def test_actuators_joints_sites(variant):
    m = load_physics(variant).model.ptr
    assert [m.actuator(i).name for i in range(m.nu)] == list(ACTUATOR_NAMES)
    np.testing.assert_allclose(m.actuator_ctrlrange[0], [-6.48, 6.48], atol=0)
    for i in range(1, 5):
        name = f"fin{i}"
        # A fin's joint, actuator and site share one name.
        j, a, s = m.joint(name), m.actuator(name), m.site(name)
        assert m.actuator_trnid[a.id, 0] == j.id
        assert m.site_bodyid[s.id] == m.body(name).id
        np.testing.assert_allclose(m.actuator_ctrlrange[a.id], [-30 * DEG, 30 * DEG], atol=1e-12)
        np.testing.assert_allclose(m.jnt_range[j.id], [-30 * DEG, 30 * DEG], atol=1e-12)
        assert m.jnt_limited[j.id]
    assert m.body("hull").id == 1


def test_planar_and_free_joints():
    mp = load_physics("planar").model.ptr
    mf = load_physics("free").model.ptr
    hull = mp.body("hull").id
    names = [mp.joint(i).name for i in range(mp.njnt) if mp.jnt_bodyid[i] == hull]
    assert names == ["x", "depth", "pitch"]
    types = [mp.jnt_type[mp.joint(n).id] for n in names]
    assert types == [mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE]
    np.testing.assert_allclose(mp.jnt_axis[mp.joint("depth").id], frames.DEPTH_AXIS_MJ, atol=0)
    np.testing.assert_allclose(mp.jnt_axis[mp.joint("pitch").id], frames.PITCH_AXIS_MJ, atol=0)
    np.testing.assert_allclose(mp.jnt_pos[mp.joint("pitch").id], 0.0, atol=0)  # hinge at the CB
    assert mf.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert (mp.nv, mf.nv) == (7, 10)
    # One vehicle description: everything but the root joints is identical.
    for attr in ("nbody", "ngeom", "nsite", "nu", "ncam", "nlight"):
        assert getattr(mp, attr) == getattr(mf, attr), attr
    np.testing.assert_allclose(mp.body_mass, mf.body_mass, atol=0)


def test_mass_properties_table1(free, planar):
    m = free.model.ptr
    d = free.data.ptr
    mujoco.mj_forward(m, d)
    hull = m.body("hull").id
    assert m.body_subtreemass[hull] == pytest.approx(P.m, abs=1e-12)
    # CG 0.0196 m below the CB (MuJoCo z up), x_g = 0.
    np.testing.assert_allclose(d.subtree_com[hull] - d.xpos[hull], [0.0, 0.0, -P.z_g], atol=1e-12)
    # Inertia about the CB (free joint: rotational block, body axes) with the fins included.
    M = _full_M(free)
    np.testing.assert_allclose(M[3:6, 3:6], np.diag([L.I_xx, P.I_yy, L.I_zz]), atol=1e-12)
    np.testing.assert_allclose(M[:3, :3], P.m * np.eye(3), atol=1e-12)
    Mp = _full_M(planar)
    # Planar: the pitch hinge sees I_yy about the CB and the rigid coupling m z_g with surge.
    assert Mp[2, 2] == pytest.approx(P.I_yy, abs=1e-12)
    assert Mp[0, 2] == pytest.approx(P.m * P.z_g, abs=1e-12)
    assert Mp[1, 2] == pytest.approx(0.0, abs=1e-12)
    # Weight is Table 1's W exactly.
    assert -m.opt.gravity[2] * P.m == pytest.approx(P.W, abs=1e-9)


def test_fin_placement_and_hinge_signs(free):
    m, d = free.model.ptr, free.data.ptr
    mujoco.mj_forward(m, d)
    hull = m.body("hull").id
    for i in range(4):
        name = f"fin{i + 1}"
        j = m.joint(name).id
        b = m.body(name).id
        # Hinge post at x = -0.638 m on the hull surface (R_ROOT), at phi_i of the force model.
        np.testing.assert_allclose(
            d.xanchor[j] - d.xpos[hull],
            frames.flip(F.x_hinge * np.eye(3)[0] + R_ROOT * F.radial(i)),
            atol=1e-12,
        )
        # Hinge axis sigma_i * e_r: positive deflection pushes along sigma_i t_i (docs/vehicle.md).
        np.testing.assert_allclose(d.xaxis[j], frames.flip(F.sigma[i] * F.radial(i)), atol=1e-12)
        # Fin mass on the hinge axis, at the area centroid radius.
        np.testing.assert_allclose(
            d.xipos[b] - d.xpos[hull],
            frames.flip(F.x_hinge * np.eye(3)[0] + F.r_cp * F.radial(i)),
            atol=1e-12,
        )


def test_xml_numbers_are_the_simulated_ones(free):
    """What the XML gives (fins, servos, timestep) is simulated as written; what params.py gives
    (hull mass properties, gravity, limits) has no copy in the XML."""
    raw = mujoco.MjModel.from_xml_path(str(scene_path()))
    built = free.model.ptr
    fins = [built.body(name).id for name in FIN_NAMES]
    for field in ("body_mass", "body_pos", "body_quat", "body_ipos", "body_inertia"):
        np.testing.assert_array_equal(getattr(raw, field)[fins], getattr(built, field)[fins], field)
    np.testing.assert_array_equal(raw.jnt_axis, built.jnt_axis)
    np.testing.assert_array_equal(raw.actuator_gainprm, built.actuator_gainprm)
    np.testing.assert_array_equal(raw.actuator_biasprm, built.actuator_biasprm)
    assert raw.opt.timestep == built.opt.timestep == 0.005
    # No second copy of Table 1: no limits, no hull inertial, MuJoCo's default gravity.
    assert not raw.actuator_ctrllimited.any() and not raw.jnt_limited[1:].any()
    assert raw.body_mass[raw.body("hull").id] != pytest.approx(
        built.body_mass[built.body("hull").id], rel=1e-3
    )
    np.testing.assert_array_equal(raw.opt.gravity, [0.0, 0.0, -9.81])


def test_fin_root_on_hull_surface():
    """The XML's hinge posts sit on the Myring hull at x_hinge (1 mm: the profile's tail curve)."""
    h = HullGeometry()
    assert float(h.radius(h.x_nose - F.x_hinge)) == pytest.approx(R_ROOT, abs=1e-3)


@pytest.mark.parametrize("variant", ["planar", "free"])
def test_keyframe_is_rest_at_10_m(variant):
    ph = load_physics(variant)
    ph.reset(keyframe_id=ph.model.name2id(KEYFRAME, "key"))
    np.testing.assert_allclose(ph.planar_state(), [0.0, 10.0, 0.0, 0.0, 0.0, 0.0], atol=0)
    np.testing.assert_allclose(ph.fin_angles(), 0.0, atol=0)


def test_sensors_read_the_state():
    """gyro, framequat, velocimeter and fin jointpos agree with the read-outs after a step."""
    ph = load_physics("free")
    ph.set_planar_state([0.0, 10.0, 0.1, 1.2, 0.05, 0.02])
    ph.set_control([3.0, 0.1, -0.1, 0.2, -0.2])
    ph.step(4)
    sensors = ph.named.data.sensordata
    nu = ph.body_velocity()
    # Sensors are MuJoCo's own computation from the same state; 1e-12 covers its roundings.
    np.testing.assert_allclose(frames.flip(sensors["gyro"]), nu[3:], atol=1e-12)
    np.testing.assert_allclose(sensors["orientation"], ph.data.qpos[3:7], atol=1e-12)
    np.testing.assert_allclose([sensors[name][0] for name in FIN_NAMES], ph.fin_angles(), atol=0)
    # The DVL sits off the CB: v_dvl = v + omega x r (hull axes).
    r = ph.named.model.site_pos["dvl"]
    v_mj = np.array(frames.flip(nu[:3])) + np.cross(frames.flip(nu[3:]), r)
    np.testing.assert_allclose(sensors["dvl"], v_mj, atol=1e-12)


def test_servo_bandwidth():
    """The fin servo's natural frequency and damping ratio stated in models/xauv.xml."""
    ph = load_physics("planar")
    m = ph.model.ptr
    M = _full_M(ph)
    hinge_inertia = M[3, 3]
    kp = m.actuator_gainprm[1, 0]
    kv = -m.actuator_biasprm[1, 2]
    assert math.sqrt(kp / hinge_inertia) == pytest.approx(60.0, rel=0.01)
    assert kv / (2 * math.sqrt(kp * hinge_inertia)) == pytest.approx(1.0, abs=0.02)


def test_scene_cameras_light_water(free):
    m = free.model.ptr
    cams = {m.camera(i).name: m.cam_mode[i] for i in range(m.ncam)}
    assert cams["track"] == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    assert cams["side"] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    assert m.vis.global_.offwidth >= 1280 and m.vis.global_.offheight >= 720
    assert m.nlight >= 1
    assert m.vis.map.fogend > m.vis.map.fogstart > 0
    assert any(m.tex_type[i] == mujoco.mjtTexture.mjTEXTURE_SKYBOX for i in range(m.ntex))
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


def test_hull_mesh_is_remus100():
    """The Myring mesh: length 1.33 m, diameter 0.191 m, volume about 0.0315 m^3 (docs/vehicle.md)."""
    spec = mujoco.MjSpec()
    mesh = spec.add_mesh()
    mesh.name = "hull"
    mesh.file = str(model_dir() / "assets" / "hull.obj")
    g = spec.worldbody.add_body().add_geom()
    g.type = mujoco.mjtGeom.mjGEOM_MESH
    g.meshname = "hull"
    g.density = 1000.0
    m = spec.compile()
    volume = m.body_mass[1] / 1000.0
    assert volume == pytest.approx(0.0315, rel=0.01)
    v = np.array(
        [
            [float(x) for x in line.split()[1:]]
            for line in (model_dir() / "assets" / "hull.obj").read_text().splitlines()
            if line.startswith("v ")
        ]
    )
    assert v[:, 0].max() - v[:, 0].min() == pytest.approx(1.3327, abs=1e-4)
    assert 2 * np.hypot(v[:, 1], v[:, 2]).max() == pytest.approx(0.191, abs=1e-4)
    assert v[:, 0].max() == pytest.approx(0.611, abs=1e-5)  # nose at x = +0.611 m from the CB


def test_build_spec_rejects_bad_timestep():
    with pytest.raises(ValueError, match="-0.1"):
        build_spec("planar", timestep=-0.1)


def test_hull_mesh_regenerates_the_asset(tmp_path):
    """``python -m xauv_mj.vehicle.hull_mesh OUT`` writes the committed models/assets/hull.obj."""
    out = write_obj(tmp_path / "hull.obj")
    assert out.read_text() == (model_dir() / "assets" / "hull.obj").read_text()
