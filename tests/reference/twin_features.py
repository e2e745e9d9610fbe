"""PyTorch twin of core/repr's feature decoding (spec 3.3), written from the spec in plain torch ops with
twin_body.py's PyTorch3D conversions, followed by SMPL-X forward kinematics and lbs() with pose blend
shapes (twin_body.py) on a small random body.

Cases:
  decode          float32; the decoded rotations go to forward kinematics as matrices (what core/repr does).
  reference_path  float64; the reference's route: decoded rotations -> axis-angle, the transform applied
                  to the re-converted root, axis-angle again, matrices for forward kinematics, and the
                  object through cont6d -> axis-angle -> matrix. Checks that skipping those round trips
                  changes neither the values nor the gradients.

Writes input.features, input.tfm, model.*, input.vertex_ids, output.*, cotangent.* and grad.features.
Usage: twin_features.py --case NAME --out FILE [--seed S]
"""
import torch

import twin_body as tb
import twin_common as tc

J, A = 52, 60
VEL_CORR_BETA = 0.1


def plausible_features(f):
    """Features as a network might predict them: a root 6D with some spurious yaw, 6D vectors off
    orthonormal, velocities that disagree with the absolute object positions."""
    root = tb.euler_angles_to_matrix(torch.stack([0.3 * torch.randn(f), 0.3 * torch.randn(f),
                                                  0.3 * torch.randn(f)], -1), "ZYX")
    rots = torch.cat([root[:, None], tb.rotations(f * (J - 1)).view(f, J - 1, 3, 3)], 1)
    poses = tb.matrix_to_rotation_6d(rots) + 0.02 * torch.randn(f, J, 6)
    obj6 = tb.matrix_to_rotation_6d(tb.rotations(f)) + 0.02 * torch.randn(f, 6)
    obj_trans = torch.tensor([0.5, -0.2, 0.8]) + 0.02 * torch.randn(f, 3).cumsum(0)
    return torch.cat([0.9 + 0.05 * torch.randn(f, 1), 0.04 * torch.randn(f, 2), 0.1 * torch.randn(f, 1),
                      poses.reshape(f, -1), 0.3 * torch.randn(f, (J - 1) * 3), 0.1 * torch.randn(f, A * 3),
                      torch.rand(f, A), obj6, obj_trans, 0.02 * torch.randn(f, 3)], 1)


def random_tfm():
    """In float64: the axis-angle round trip of the reference path projects a slightly non-orthonormal
    matrix, which is steep for roots near a half turn, so the twin's transform must be a rotation to
    double precision (ours is its float32 rounding)."""
    t = torch.eye(4, dtype=torch.float64)
    t[:3, :3] = tb.axis_angle_to_matrix(torch.tensor([0.2, -0.3, 2.5], dtype=torch.float64))
    t[:3, 3] = torch.randn(3, dtype=torch.float64)
    return t


def vel_corr(vel, abs_pred, beta):
    """p_0 = a_0; p_t = p_{t-1} + v_{t-1} + beta (a_t - (p_{t-1} + v_{t-1}))."""
    pos = [abs_pred[0]]
    for t in range(1, vel.shape[0]):
        pos_int = pos[-1] + vel[t - 1]
        pos.append(pos_int + beta * (abs_pred[t] - pos_int))
    return torch.stack(pos, 0)


def decode(x, tfm, via_axis_angle):
    f = x.shape[0]
    height, lin_vel, rot_vel = x[:, 0], x[:, 1:3], x[:, 3]
    poses6 = x[:, 4:316].reshape(f, J, 6)
    joints_local = x[:, 316:469].reshape(f, J - 1, 3)
    local_points, contacts = x[:, 469:649].reshape(f, A, 3), x[:, 649:709]
    obj6, obj_abs, obj_vel = x[:, 709:715], x[:, 715:718], x[:, 718:721]

    # Heading and trajectory: exclusive cumulative sums (the last velocities are dummies).
    zero = torch.zeros(1, dtype=x.dtype)
    psi = torch.cat([zero, torch.cumsum(rot_vel[:-1], 0)])
    rot_z = tb._axis_angle_rotation("Z", psi)
    vel_world = torch.einsum("bjk,bk->bj", rot_z[:, :2, :2], lin_vel)
    tau = torch.cat([torch.zeros(1, 2, dtype=x.dtype), torch.cumsum(vel_world[:-1], 0)])
    xy = torch.einsum("bjk,blk->blj", rot_z[:, :2, :2], joints_local[..., :2])
    joints = torch.cat([torch.zeros(f, 1, 3, dtype=x.dtype),
                        torch.stack([xy[..., 0], xy[..., 1], joints_local[..., 2]], -1)], 1)
    trans = torch.cat([tau, height[:, None]], 1)
    joints = joints + trans[:, None]

    # Root: the predicted yaw is replaced by the integrated heading.
    mats = tb.rotation_6d_to_matrix(poses6)
    euler = tb.matrix_to_euler_angles(mats[:, 0], "ZYX")
    root = rot_z @ tb._axis_angle_rotation("Y", euler[:, 1]) @ tb._axis_angle_rotation("X", euler[:, 2])
    local = torch.cat([root[:, None], mats[:, 1:]], 1)

    obj_ref = tb.rotation_6d_to_matrix(obj6)  # the reference's row-vector convention
    if via_axis_angle:
        obj_ref = tb.axis_angle_to_matrix(tb.matrix_to_axis_angle(obj_ref))
    obj_trans = vel_corr(obj_vel, obj_abs, VEL_CORR_BETA)

    # The transform applies to the body only.
    rg, tg = tfm[:3, :3], tfm[:3, 3]
    joints = torch.einsum("ij,tbj->tbi", rg, joints) + tg
    trans = torch.einsum("ij,tj->ti", rg, trans) + tg
    if via_axis_angle:
        mats = tb.axis_angle_to_matrix(tb.matrix_to_axis_angle(local))
        local = tb.axis_angle_to_matrix(tb.matrix_to_axis_angle(
            torch.cat([(rg @ mats[:, 0])[:, None], mats[:, 1:]], 1)))
    else:
        local = torch.cat([(rg @ local[:, 0])[:, None], local[:, 1:]], 1)
    return {"local_rot": local, "trans": trans, "joints": joints, "object_rot": obj_ref.transpose(-1, -2),
            "object_trans": obj_trans, "contacts": contacts, "local_points": local_points}


def features_case(dtype, via_axis_angle):
    f, v = 24, 300
    model32 = tb.random_model(v, True)
    ids = torch.randperm(v)[:80]
    x32, tfm64 = plausible_features(f), random_tfm()
    # twin_body's FK and LBS make their buffers in the default dtype; the inputs stay the float32 draws.
    torch.set_default_dtype(dtype)
    model = {k: t.to(dtype) for k, t in model32.items()}
    tfm = tfm64.to(dtype)

    def fn(features):
        out = decode(features, tfm, via_axis_angle)
        global_rot, fk_joints = tb.forward_kinematics(out["local_rot"], out["trans"], model["rest_joints"])
        out["fk_joints"] = fk_joints
        out["verts"] = tb.lbs(model, global_rot, fk_joints, out["local_rot"])[:, ids]
        return out
    t = tb.run({"features": x32.to(dtype)}, fn)
    t.update({"model." + k: m for k, m in model32.items()})
    t["input.tfm"] = tfm
    t["input.vertex_ids"] = ids
    return t


def case_decode():
    return features_case(torch.float32, False)


def case_reference_path():
    return features_case(torch.float64, True)


if __name__ == "__main__":
    tc.main_cases(globals())
