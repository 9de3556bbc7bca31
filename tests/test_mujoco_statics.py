"""The statics of SPEC §11.2 against MuJoCo, on the MJCF that hexaload exports (issue 18).

For each design and random feasible loading pose, the exported closed-chain model is compiled by
MuJoCo and held still (qvel = 0, mj_forward). The six actuator forces u and the 18
connect-constraint forces lambda come from ONE linear solve of the equilibrium

    qfrc_bias = B^T u + J_eq^T lambda + qfrc_test

(B: MuJoCo's actuator moment matrix, J_eq: its equality-constraint Jacobian, qfrc_test: the
specimen's reaction -f n applied at the model's site Q by mj_applyFT), not a settled simulation.
u must equal hexaload's leg forces, as the library computes them (``static_leg_forces``, and
``pose_state``, the function behind ``hexaload pose``, at every pose) and as
``hexaload pose --json`` prints them (every sixth pose through the command's boundary in this
process; the first pose of each design as a subprocess, the installed command), and
the force each rod puts on the platform at A_i (-lambda_i) must equal ``F_i s_i + G_i``
(``leg_weights``), all to 1e-6 of the largest leg force.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from hexaload.export import MIN_MASS, mjcf_model, rig_pose  # noqa: E402
from hexaload.model import BUILTIN_DESIGNS, Design, Rig, check_poses, loading_pose, mechanism  # noqa: E402
from hexaload.model.bodies import BODY_NAMES  # noqa: E402
from hexaload.model.pose import pose_state  # noqa: E402
from hexaload.model.statics import leg_weights, static_leg_forces  # noqa: E402
from tests.conftest import random_designs, run_cli  # noqa: E402
from tests.hostile import cli  # noqa: E402

#: Heavy legs and platform, off-axis centres of mass, a tilted gravity (a rig on a slope), sized legs.
HEAVY = dict(
    barrel_diameter=90.0, bore_diameter=60.0, rod_diameter=40.0, loading_rod_diameter=50.0,
    barrel_mass=40.0, rod_mass=15.0, barrel_com=170.0, rod_com=130.0, moving_mass=400.0,
    moving_com=(35.0, -20.0, 150.0), gravity=(1.2, -0.8, -9.7), test_force=12_000.0,
    test_force_sense="both",
)  # fmt: skip

N_POSES = 30
RTOL = 1e-6


def _designs() -> list[tuple[str, np.ndarray, str, int]]:
    """(label, design, loading side, seed of the poses)."""
    third = random_designs(np.random.default_rng(18), 1)[0]
    return [
        ("baseline", np.array(BUILTIN_DESIGNS["baseline"]), "inboard", 1),
        ("paper-optimum", np.array(BUILTIN_DESIGNS["paper-optimum"]), "inboard", 2),
        ("random-18", third, "inboard", 3),
        ("baseline-outboard", np.array(BUILTIN_DESIGNS["baseline"]), "outboard", 4),
    ]


def feasible_poses(x, rig: Rig, seed: int, n: int = N_POSES) -> np.ndarray:
    """``n`` random feasible loading directions ``(phi_deg, psi_deg)`` of design ``x``, shape (n, 2)."""
    rng = np.random.default_rng(seed)
    mech = mechanism(x, rig)
    psi = rng.uniform(0.0, np.deg2rad(30.0), 20 * n)
    phi = rng.uniform(0.0, 2 * np.pi, 20 * n)
    p, R = loading_pose(mech, psi, phi)
    ok = check_poses(mech, p, R).feasible
    assert ok.sum() >= n, f"only {ok.sum()} feasible poses of {20 * n}"
    return np.rad2deg(np.stack([phi[ok][:n], psi[ok][:n]], axis=-1))


def mujoco_statics(xml: str, force: float) -> dict[str, np.ndarray]:
    """Actuator and connect forces holding the exported model still at its qpos0 (one solve).

    ``force`` > 0: the rod pushes the specimen along n, so the specimen pushes the platform with
    ``-force n`` at Q.
    """
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    J = d.efc_J.reshape(d.nefc, m.nv)[eq]
    moment = np.zeros((m.nu, m.nv))
    if hasattr(d, "moment_rownnz"):  # MuJoCo >= 3.2.3 stores the moment arms sparse
        mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    else:
        moment[:] = d.actuator_moment.reshape(m.nu, m.nv)
    platform = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "platform")
    q = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "Q")].copy()
    n = d.xmat[platform].reshape(3, 3)[:, 2]
    qfrc_test = np.zeros(m.nv)
    mujoco.mj_applyFT(m, d, -force * n, np.zeros(3), q, platform, qfrc_test)
    A = np.hstack([moment.T, J.T])
    assert A.shape == (m.nv, m.nv) == (24, 24)
    x = np.linalg.solve(A, d.qfrc_bias - qfrc_test)
    residual = A @ x - (d.qfrc_bias - qfrc_test)
    return {"u": x[: m.nu], "connect": x[m.nu :].reshape(6, 3), "residual": residual, "model": m, "data": d}


def pose_json(design: Design, rig_file, phi: float, psi: float, *, subprocess: bool = False) -> dict:
    """``hexaload pose --json`` of a design and rig file at ``(phi, psi)`` (deg)."""
    args = ["pose", "--design", ",".join(repr(float(v)) for v in design.to_array()), "--rig", rig_file,
            "--phi", repr(float(phi)), "--psi", repr(float(psi)), "--json"]  # fmt: skip
    if subprocess:
        proc = run_cli(*args, cwd=rig_file.parent)
        assert proc.returncode == 0, proc.stderr
        return json.loads(proc.stdout)
    res = cli(*args)
    assert res.code == 0, res.err
    return json.loads(res.out)


@pytest.mark.parametrize("label,x,side,seed", _designs(), ids=[c[0] for c in _designs()])
def test_leg_forces_agree_with_mujoco(label, x, side, seed, tmp_path):
    rig = Rig(loading_side=side, **HEAVY)
    rig_file = tmp_path / "rig.toml"
    rig_file.write_text(rig.to_toml(), encoding="utf-8")
    design = Design.from_array(x)
    mech = mechanism(x, rig)
    worst_u = worst_connect = worst_cli = 0.0
    for k, (phi, psi) in enumerate(feasible_poses(x, rig, seed=seed)):
        rp = rig_pose(design, rig, pose=(phi, psi))
        assert rp.feasible
        sense, force = ("push", rig.test_force) if k % 2 == 0 else ("pull", -rig.test_force)
        sol = mujoco_statics(mjcf_model(rp), force)
        F = static_leg_forces(mech, rp.position, rp.rotation, force)
        scale = np.abs(F).max()
        assert np.abs(sol["residual"]).max() < 1e-9 * scale
        # the actuator forces are hexaload's leg forces (> 0 pushes the platform) ...
        err_u = np.abs(sol["u"] - F).max() / scale
        # ... and those of `hexaload pose` (its function; its JSON every sixth pose), at the same pose
        state = pose_state(mech, np.deg2rad(psi), np.deg2rad(phi))
        forces = [state.leg_forces_n[sense]]
        if k % 6 == 0:
            doc = pose_json(design, rig_file, phi, psi, subprocess=k == 0)
            np.testing.assert_allclose(doc["position_mm"], rp.position, rtol=0, atol=1e-9)
            np.testing.assert_allclose(doc["platform_joints_mm"], rp.platform_joints, rtol=0, atol=1e-9)
            forces.append(np.array(doc["leg_forces_n"][sense]))
        err_cli = max(np.abs(sol["u"] - f).max() / scale for f in forces)
        assert err_cli < RTOL, (label, phi, psi, err_cli)
        worst_cli = max(worst_cli, err_cli)
        # the force each rod puts on the platform at A_i: F_i s_i + G_i (the leg's weight there)
        G = leg_weights(mech, rp.position, rp.rotation)
        on_platform = F[:, None] * rp.axes + G
        err_c = np.abs(-sol["connect"] - on_platform).max() / scale
        assert err_u < RTOL, (label, phi, psi, err_u)
        assert err_c < RTOL, (label, phi, psi, err_c)
        worst_u, worst_connect = max(worst_u, err_u), max(worst_connect, err_c)
    # the agreement is at rounding level, far inside the tolerance
    assert max(worst_u, worst_connect, worst_cli) < 1e-9, (worst_u, worst_connect, worst_cli)


def test_the_model_is_the_rig_at_its_pose():
    """qpos0 is the pose: bodies at B_i, A_i, P with R; centres of mass, masses and gravity of
    SPEC §11.2; universal-joint axes perpendicular to the leg and to each other; slide along it."""
    rig = Rig(**HEAVY)
    x = np.array(BUILTIN_DESIGNS["paper-optimum"])
    rp = rig_pose(Design.from_array(x), rig, pose=(40.0, 12.0))
    mech = rp.mech
    m = mujoco.MjModel.from_xml_string(mjcf_model(rp))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    body = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
    joint = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, m.nbody)}
    assert names == set(BODY_NAMES[:12]) | {"platform"}
    assert (m.nv, m.nu, m.neq) == (24, 6, 6)
    np.testing.assert_array_equal(m.opt.gravity, rig.gravity)
    s = rp.axes
    for i in range(6):
        leg = f"leg{i + 1}"
        b, r = body(f"{leg}/barrel"), body(f"{leg}/rod")
        np.testing.assert_allclose(d.xpos[b] * 1000, rp.base_joints[i], atol=1e-9)
        np.testing.assert_allclose(d.xpos[r] * 1000, rp.platform_joints[i], atol=1e-9)
        np.testing.assert_allclose(d.xipos[b] * 1000, rp.base_joints[i] + mech.barrel_com * s[i], atol=1e-9)
        np.testing.assert_allclose(d.xipos[r] * 1000, rp.platform_joints[i] - mech.rod_com * s[i], atol=1e-9)
        assert m.body_mass[b] == rig.barrel_mass and m.body_mass[r] == rig.rod_mass
        u1, u2, slide = (d.xaxis[joint(f"{leg}/{j}")] for j in ("u1", "u2", "slide"))
        np.testing.assert_allclose(d.xanchor[joint(f"{leg}/u1")] * 1000, rp.base_joints[i], atol=1e-9)
        assert abs(u1 @ s[i]) < 1e-12 and abs(u2 @ s[i]) < 1e-12 and abs(u1 @ u2) < 1e-12
        np.testing.assert_allclose(slide, s[i], atol=1e-12)
    pf = body("platform")
    np.testing.assert_allclose(d.xpos[pf] * 1000, rp.position, atol=1e-9)
    np.testing.assert_allclose(d.xmat[pf].reshape(3, 3), rp.rotation, atol=1e-12)
    np.testing.assert_allclose(d.xipos[pf] * 1000, rp.position + rp.rotation @ mech.moving_com, atol=1e-9)
    assert m.body_mass[pf] == rig.moving_mass
    q = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "Q")] * 1000
    np.testing.assert_allclose(q, mech.specimen_point, atol=1e-9)
    # the connect constraints hold at qpos0
    eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert np.abs(d.efc_pos[eq]).max() < 1e-12


def test_zero_masses_compile_and_leave_the_statics_unchanged():
    """Every mass 0: the bodies get MIN_MASS, and the leg forces stay hexaload's massless ones
    (the floor's weight moves them by far less than the 1e-6 relative of the check)."""
    rig = Rig(gravity=(0.5, 0.3, -9.81), barrel_diameter=0.0)
    x = np.array(BUILTIN_DESIGNS["baseline"])
    mech = mechanism(x, rig)
    worst = 0.0
    for phi, psi in feasible_poses(x, rig, seed=5, n=5):
        rp = rig_pose(Design.from_array(x), rig, pose=(phi, psi))
        sol = mujoco_statics(mjcf_model(rp), rig.test_force)
        np.testing.assert_array_equal(sol["model"].body_mass[1:], MIN_MASS)
        F = static_leg_forces(mech, rp.position, rp.rotation, rig.test_force)
        worst = max(worst, np.abs(sol["u"] - F).max() / np.abs(F).max())
    # 13 bodies of 1e-6 kg weigh 1.3e-4 N: against ~1e3 N leg forces that is ~1e-7 at most
    assert worst < RTOL, worst
