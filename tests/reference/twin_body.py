"""PyTorch twins of core/body: PyTorch3D's rotation conversions (re-implemented from its code in plain
torch ops, the "copysign" matrix_to_quaternion that the reference's rotation_conversions.py uses;
Debian has no pytorch3d), SMPL-X's forward kinematics (batch_rigid_transform) with the pelvis-world
translation of spec 1, and SMPL-X's lbs() with pose blend shapes.

Each case draws random inputs, runs forward and backward with random cotangents, and writes input.*,
output.*, cotangent.*, grad.* (and model.*) to one safetensors file for the C++ parity test.
Usage: twin_body.py --case NAME --out FILE [--seed S]
"""
import math

import torch
import torch.nn.functional as F

import twin_common as tc

# SMPL-X kinematic tree restricted to the 52 joints of spec 2.2 (core/body/skeleton.h).
PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 22, 23, 20,
           25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50]
J = 52


# ---- PyTorch3D rotation conversions ----

def quaternion_to_matrix(quaternions):
    r, i, j, k = torch.unbind(quaternions, -1)
    two_s = 2.0 / (quaternions * quaternions).sum(-1)
    o = torch.stack((1 - two_s * (j * j + k * k), two_s * (i * j - k * r), two_s * (i * k + j * r),
                     two_s * (i * j + k * r), 1 - two_s * (i * i + k * k), two_s * (j * k - i * r),
                     two_s * (i * k - j * r), two_s * (j * k + i * r), 1 - two_s * (i * i + j * j)), -1)
    return o.reshape(quaternions.shape[:-1] + (3, 3))


def _copysign(a, b):
    signs_differ = (a < 0) != (b < 0)
    return torch.where(signs_differ, -a, a)


def _sqrt_positive_part(x):
    ret = torch.zeros_like(x)
    positive_mask = x > 0
    ret[positive_mask] = torch.sqrt(x[positive_mask])
    return ret


def matrix_to_quaternion(matrix):
    m00, m11, m22 = matrix[..., 0, 0], matrix[..., 1, 1], matrix[..., 2, 2]
    o0 = 0.5 * _sqrt_positive_part(1 + m00 + m11 + m22)
    x = 0.5 * _sqrt_positive_part(1 + m00 - m11 - m22)
    y = 0.5 * _sqrt_positive_part(1 - m00 + m11 - m22)
    z = 0.5 * _sqrt_positive_part(1 - m00 - m11 + m22)
    o1 = _copysign(x, matrix[..., 2, 1] - matrix[..., 1, 2])
    o2 = _copysign(y, matrix[..., 0, 2] - matrix[..., 2, 0])
    o3 = _copysign(z, matrix[..., 1, 0] - matrix[..., 0, 1])
    return torch.stack((o0, o1, o2, o3), -1)


def _sin_half_over_angle(angles):
    eps = 1e-6
    small_angles = angles.abs() < eps
    out = torch.empty_like(angles)
    out[~small_angles] = torch.sin(angles[~small_angles] * 0.5) / angles[~small_angles]
    # for x small, sin(x/2) is about x/2 - (x/2)^3/6, so sin(x/2)/x is about 1/2 - (x*x)/48
    out[small_angles] = 0.5 - (angles[small_angles] * angles[small_angles]) / 48
    return out


def axis_angle_to_quaternion(axis_angle):
    angles = torch.norm(axis_angle, p=2, dim=-1, keepdim=True)
    half_angles = angles * 0.5
    return torch.cat([torch.cos(half_angles), axis_angle * _sin_half_over_angle(angles)], dim=-1)


def quaternion_to_axis_angle(quaternions):
    norms = torch.norm(quaternions[..., 1:], p=2, dim=-1, keepdim=True)
    half_angles = torch.atan2(norms, quaternions[..., :1])
    angles = 2 * half_angles
    return quaternions[..., 1:] / _sin_half_over_angle(angles)


def axis_angle_to_matrix(axis_angle):
    return quaternion_to_matrix(axis_angle_to_quaternion(axis_angle))


def matrix_to_axis_angle(matrix):
    return quaternion_to_axis_angle(matrix_to_quaternion(matrix))


def rotation_6d_to_matrix(d6):
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = F.normalize(a1, dim=-1)
    b2 = a2 - (b1 * a2).sum(-1, keepdim=True) * b1
    b2 = F.normalize(b2, dim=-1)
    b3 = torch.cross(b1, b2, dim=-1)
    return torch.stack((b1, b2, b3), dim=-2)


def matrix_to_rotation_6d(matrix):
    return matrix[..., :2, :].clone().reshape(matrix.shape[:-2] + (6,))


def _axis_angle_rotation(axis, angle):
    cos, sin = torch.cos(angle), torch.sin(angle)
    one, zero = torch.ones_like(angle), torch.zeros_like(angle)
    if axis == "X":
        flat = (one, zero, zero, zero, cos, -sin, zero, sin, cos)
    elif axis == "Y":
        flat = (cos, zero, sin, zero, one, zero, -sin, zero, cos)
    else:
        flat = (cos, -sin, zero, sin, cos, zero, zero, zero, one)
    return torch.stack(flat, -1).reshape(angle.shape + (3, 3))


def euler_angles_to_matrix(euler_angles, convention):
    mats = [_axis_angle_rotation(c, e) for c, e in zip(convention, torch.unbind(euler_angles, -1))]
    return mats[0] @ mats[1] @ mats[2]


def _index_from_letter(letter):
    return {"X": 0, "Y": 1, "Z": 2}[letter]


def _angle_from_tan(axis, other_axis, data, horizontal, tait_bryan):
    i1, i2 = {"X": (2, 1), "Y": (0, 2), "Z": (1, 0)}[axis]
    if horizontal:
        i2, i1 = i1, i2
    even = (axis + other_axis) in ["XY", "YZ", "ZX"]
    if horizontal == even:
        return torch.atan2(data[..., i1], data[..., i2])
    if tait_bryan:
        return torch.atan2(-data[..., i2], data[..., i1])
    return torch.atan2(data[..., i2], -data[..., i1])


def matrix_to_euler_angles(matrix, convention):
    i0, i2 = _index_from_letter(convention[0]), _index_from_letter(convention[2])
    central = torch.asin(matrix[..., i0, i2] * (-1.0 if i0 - i2 in [-1, 2] else 1.0))
    o = (_angle_from_tan(convention[0], convention[1], matrix[..., i2], False, True), central,
         _angle_from_tan(convention[2], convention[1], matrix[..., i0, :], True, True))
    return torch.stack(o, -1)


# ---- inputs ----

def scaled_rows(x, norms):
    """Rows of x rescaled to the given norms."""
    x = x.clone()
    for r, n in enumerate(norms):
        x[r] = x[r] / x[r].norm() * n
    return x


def regular_unit_quaternions(n):
    """Unit quaternions, w >= 0, every component at least 0.1 in magnitude: matrix_to_quaternion's
    square roots are steep wherever a component is near 0, which would measure float32 rounding
    instead of the formulas."""
    out = []
    while len(out) < n:
        q = torch.randn(4, dtype=torch.float64)
        q = q / q.norm() * (1 if q[0] >= 0 else -1)
        if q.abs().min() >= 0.1:
            out.append(q)
    return torch.stack(out).float()


def rotations(n):
    return quaternion_to_matrix(regular_unit_quaternions(n))


def random_rest_joints():
    j = torch.zeros(J, 3)
    for i in range(1, J):
        j[i] = j[PARENTS[i]] + 0.1 * torch.randn(3)
    return j


def random_model(v, pose_dirs):
    """A body with v vertices around the joints, 1-4 skinning influences per vertex (dense weights)."""
    rest_joints = random_rest_joints()
    home = torch.randint(0, J, (v,))
    rest = rest_joints[home] + 0.05 * torch.randn(v, 3)
    w = torch.zeros(v, J)
    for i in range(v):
        js = torch.cat([home[i:i + 1], torch.randperm(J)[:int(torch.randint(0, 4, ()))]]).unique()
        w[i, js] = 0.1 + torch.rand(len(js))
    w = w / w.sum(1, keepdim=True)
    model = {"rest_vertices": rest, "weights": w, "rest_joints": rest_joints}
    if pose_dirs:
        model["pose_dirs"] = 0.01 * torch.randn(v * 3, (J - 1) * 9)
    return model


# ---- FK and LBS, as SMPL-X writes them ----

def forward_kinematics(local_rot, trans, rest_joints):
    """smplx.lbs.batch_rigid_transform, then the translation that puts the pelvis at trans."""
    f = local_rot.shape[0]
    rel = rest_joints.clone()
    rel[1:] = rel[1:] - rest_joints[PARENTS[1:]]
    tm = torch.zeros(f, J, 4, 4)
    tm[:, :, :3, :3] = local_rot
    tm[:, :, :3, 3] = rel
    tm[:, :, 3, 3] = 1
    chain = [tm[:, 0]]
    for i in range(1, J):
        chain.append(chain[PARENTS[i]] @ tm[:, i])
    transforms = torch.stack(chain, dim=1)
    joints = transforms[:, :, :3, 3] + (trans - rest_joints[0])[:, None]
    return transforms[:, :, :3, :3], joints


def lbs(model, global_rot, joints, local_rot):
    """smplx.lbs.lbs from the global transforms: v = sum_j w_j A_j [v_posed; 1]."""
    f = global_rot.shape[0]
    v_posed = model["rest_vertices"][None].expand(f, -1, -1)
    if local_rot is not None:
        pose_feature = (local_rot[:, 1:] - torch.eye(3)).reshape(f, -1)
        v_posed = v_posed + (pose_feature @ model["pose_dirs"].t()).view(f, -1, 3)
    a = torch.zeros(f, J, 4, 4)
    a[:, :, :3, :3] = global_rot
    a[:, :, :3, 3] = joints - (global_rot @ model["rest_joints"][None, :, :, None])[..., 0]
    a[:, :, 3, 3] = 1
    t = (model["weights"] @ a.view(f, J, 16)).view(f, -1, 4, 4)
    homo = torch.cat([v_posed, torch.ones_like(v_posed[..., :1])], dim=-1)
    return (t @ homo[..., None])[:, :, :3, 0]


# ---- cases ----

def run(inputs, outputs_fn):
    """Leaves from inputs, outputs from outputs_fn(**leaves), random cotangents, gradients."""
    leaves = {k: v.clone().requires_grad_(v.is_floating_point()) for k, v in inputs.items()}
    outputs = outputs_fn(**leaves)
    cots = {k: torch.randn_like(v) for k, v in outputs.items()}
    sum((cots[k] * v).sum() for k, v in outputs.items()).backward()
    t = {"input." + k: v.detach() for k, v in leaves.items()}
    t.update({"output." + k: v.detach() for k, v in outputs.items()})
    t.update({"cotangent." + k: v for k, v in cots.items()})
    t.update({"grad." + k: (v.grad if v.grad is not None else torch.zeros_like(v)) for k, v in leaves.items()
              if v.is_floating_point()})
    return t


CONVERSIONS = {
    "axis_angle_to_quaternion": axis_angle_to_quaternion,
    "quaternion_to_axis_angle": quaternion_to_axis_angle,
    "quaternion_to_matrix": quaternion_to_matrix,
    "matrix_to_quaternion": matrix_to_quaternion,
    "axis_angle_to_matrix": axis_angle_to_matrix,
    "matrix_to_axis_angle": matrix_to_axis_angle,
    "rotation_6d_to_matrix": rotation_6d_to_matrix,
    "matrix_to_rotation_6d": matrix_to_rotation_6d,
    "euler_zyx_to_matrix": lambda e: euler_angles_to_matrix(e, "ZYX"),
    "euler_xyz_to_matrix": lambda e: euler_angles_to_matrix(e, "XYZ"),
    "matrix_to_euler_zyx": lambda m: matrix_to_euler_angles(m, "ZYX"),
    "matrix_to_euler_xyz": lambda m: matrix_to_euler_angles(m, "XYZ"),
    "rotation_z": lambda a: _axis_angle_rotation("Z", a),
}


def case_rotations():
    n = 64
    # Axis-angle: ordinary, the small-angle branch (< 1e-6), small but regular, near pi.
    aa = scaled_rows(torch.randn(n, 3), [1e-7, 4e-7, 1e-4, 1e-2, math.pi - 1e-3, math.pi - 1e-2])
    qa = regular_unit_quaternions(n)
    qa[0] = torch.tensor([1.0, 1e-8, -2e-8, 0.0])  # tiny angle: the small-angle branch
    d6 = torch.randn(n, 6)
    d6[0, 3:] = -1.5 * d6[0, :3] + 0.05 * torch.randn(3)  # nearly parallel rows
    mats = rotations(n)
    ins = {"axis_angle_to_quaternion": aa, "quaternion_to_axis_angle": qa,
           "quaternion_to_matrix": torch.randn(n, 4), "matrix_to_quaternion": mats,
           "axis_angle_to_matrix": aa, "matrix_to_axis_angle": mats, "rotation_6d_to_matrix": d6,
           "matrix_to_rotation_6d": mats, "euler_zyx_to_matrix": torch.randn(n, 3),
           "euler_xyz_to_matrix": torch.randn(n, 3), "matrix_to_euler_zyx": mats,
           "matrix_to_euler_xyz": mats, "rotation_z": 2 * torch.randn(n)}
    return run(ins, lambda **x: {k: CONVERSIONS[k](v) for k, v in x.items()})


def case_fk():
    f = 4
    rest_joints = random_rest_joints()
    ins = {"local_rot": axis_angle_to_matrix(0.5 * torch.randn(f, J, 3)), "trans": torch.randn(f, 3)}

    def fn(local_rot, trans):
        g, j = forward_kinematics(local_rot, trans, rest_joints)
        return {"global_rot": g, "joints": j}
    t = run(ins, fn)
    t["model.rest_joints"] = rest_joints
    return t


def lbs_case(pose_dirs, subset):
    f, v = 3, 300
    model = random_model(v, pose_dirs)
    ids = torch.randperm(v)[:40] if subset else torch.arange(v)
    ins = {"global_rot": rotations(f * J).view(f, J, 3, 3), "joints": 0.5 * torch.randn(f, J, 3)}
    if pose_dirs:
        ins["local_rot"] = rotations(f * J).view(f, J, 3, 3)
    t = run(ins, lambda global_rot, joints, local_rot=None: {
        "verts": lbs(model, global_rot, joints, local_rot)[:, ids]})
    t.update({"model." + k: v for k, v in model.items()})
    t["input.vertex_ids"] = ids
    return t


def case_lbs_plain():
    return lbs_case(False, False)


def case_lbs_pose_dirs():
    return lbs_case(True, False)


def case_lbs_subset():
    return lbs_case(True, True)


def case_body():
    """local rotations + root translation -> FK -> LBS with pose blend shapes on a vertex subset."""
    f, v = 3, 300
    model = random_model(v, True)
    ids = torch.randperm(v)[:60]
    ins = {"local_rot": axis_angle_to_matrix(0.5 * torch.randn(f, J, 3)), "trans": torch.randn(f, 3)}

    def fn(local_rot, trans):
        g, j = forward_kinematics(local_rot, trans, model["rest_joints"])
        return {"verts": lbs(model, g, j, local_rot)[:, ids], "joints": j}
    t = run(ins, fn)
    t.update({"model." + k: v for k, v in model.items()})
    t["input.vertex_ids"] = ids
    return t


if __name__ == "__main__":
    tc.main_cases(globals())
