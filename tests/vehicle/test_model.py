"""The MJCF vehicle: names, limits, mass properties (Table 1), fins, cameras and both configurations."""

import math

import mujoco
import numpy as np
import pytest

from xauv_mj.vehicle import frames
from xauv_mj.vehicle.params import ActuatorParams, FinGeometry, LateralParams, VehicleParams
from xauv_mj.vehicle.physics import ACTUATOR_NAMES, build_spec, load_physics, model_dir, scene_path

P = VehicleParams()
L = LateralParams()
F = FinGeometry()
A = ActuatorParams()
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


@pytest.mark.parametrize("config", ["planar", "free"])
def test_actuators_joints_sites(config):
    m = load_physics(config).model.ptr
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
    assert m.body_mass[m.body("fin1").id] == pytest.approx(A.fin_mass, abs=0)


def test_fin_placement_and_hinge_signs(free):
    m, d = free.model.ptr, free.data.ptr
    mujoco.mj_forward(m, d)
    hull = m.body("hull").id
    for i in range(4):
        name = f"fin{i + 1}"
        j = m.joint(name).id
        b = m.body(name).id
        # Hinge post at x = -0.638 m on the hull surface (r_root), at phi_i.
        np.testing.assert_allclose(
            d.xanchor[j] - d.xpos[hull],
            frames.flip(F.x_hinge * np.eye(3)[0] + F.r_root * F.radial(i)),
            atol=1e-12,
        )
        # Hinge axis sigma_i * e_r: positive deflection pushes along sigma_i t_i (vehicle.md).
        np.testing.assert_allclose(d.xaxis[j], frames.flip(F.sigma[i] * F.radial(i)), atol=1e-12)
        # Fin mass on the hinge axis, at the area centroid radius.
        np.testing.assert_allclose(
            d.xipos[b] - d.xpos[hull],
            frames.flip(F.x_hinge * np.eye(3)[0] + F.r_cp * F.radial(i)),
            atol=1e-12,
        )


def test_xml_defaults_match_params(free):
    """xauv.xml's own numbers equal what load_physics sets from params (the file is not stale)."""
    raw = mujoco.MjModel.from_xml_path(str(scene_path()))
    built = free.model.ptr
    # The XML carries 6-digit values; 1e-5 relative covers that rounding.
    np.testing.assert_allclose(raw.body_mass, built.body_mass, rtol=1e-5)
    np.testing.assert_allclose(raw.body_ipos, built.body_ipos, rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(raw.body_inertia, built.body_inertia, rtol=1e-4)
    np.testing.assert_allclose(raw.body_pos, built.body_pos, atol=1e-7)
    np.testing.assert_allclose(np.abs(raw.body_quat), np.abs(built.body_quat), atol=1e-8)
    np.testing.assert_allclose(raw.jnt_axis, built.jnt_axis, atol=0)
    np.testing.assert_allclose(raw.actuator_gainprm[:, :3], built.actuator_gainprm[:, :3], rtol=1e-9)
    np.testing.assert_allclose(raw.actuator_biasprm[:, :3], built.actuator_biasprm[:, :3], rtol=1e-9)
    np.testing.assert_allclose(raw.actuator_ctrlrange, built.actuator_ctrlrange, atol=1e-10)
    np.testing.assert_allclose(raw.opt.gravity, built.opt.gravity, rtol=1e-9)
    assert raw.opt.timestep == built.opt.timestep == 0.005


def test_servo_bandwidth():
    """The fin servo's natural frequency and damping ratio stated in ActuatorParams."""
    ph = load_physics("planar")
    m = ph.model.ptr
    M = _full_M(ph)
    I = M[3, 3]
    kp = m.actuator_gainprm[1, 0]
    kv = -m.actuator_biasprm[1, 2]
    assert math.sqrt(kp / I) == pytest.approx(60.0, rel=0.01)
    assert kv / (2 * math.sqrt(kp * I)) == pytest.approx(1.0, abs=0.02)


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
    """The Myring mesh: length 1.33 m, diameter 0.191 m, volume about 0.0315 m^3 (vehicle.md)."""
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
