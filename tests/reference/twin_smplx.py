"""numpy twin of the SMPL-X loader + forward kinematics + LBS: a random model in the real SMPL-X
layout (smplx_synth.py) posed by SMPL-X's own LBS with pose blend shapes (smplx/lbs.py), beta = 0,
expression = 0, flat hand mean, jaw and eyes at zero.

Writes the model files to --model-dir and, to --out, for F frames: rot [F, 55, 3, 3] (smplx's
batch_rodrigues of the pose), transl [F, 3], joints [F, 55, 3], vertices [F, V, 3] (with transl),
and rest_joints [55, 3] (J_regressor . v_template). Frame 0 is the rest pose.
Usage: twin_smplx.py --out FILE --model-dir DIR [--seed S] [--frames F]
"""
import argparse

import numpy as np

import smplx_synth as ss


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--model-dir", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=4)
    args = ap.parse_args()
    npz, _, _, _ = ss.write_model(args.model_dir, args.seed)
    rng = np.random.default_rng(args.seed + 100)
    F = args.frames
    pose = np.zeros((F, ss.JOINTS, 3))
    pose[1:, 0] = rng.normal(scale=1.5, size=(F - 1, 3))      # any root orientation
    pose[1:, 1:22] = rng.normal(scale=0.4, size=(F - 1, 21, 3))
    pose[1:, 25:] = rng.normal(scale=0.3, size=(F - 1, 30, 3))  # fingers; jaw and eyes (22-24) stay 0
    transl = rng.normal(scale=0.5, size=(F, 3))
    verts, joints, rot, rest = ss.smplx_forward(npz, pose, transl)
    ss.save_safetensors(args.out, {"rot": rot, "transl": transl, "joints": joints, "vertices": verts,
                                   "rest_joints": rest})


if __name__ == "__main__":
    main()
