#!/usr/bin/python3
"""Converts SMPL-X's MANO_SMPLX_vertex_ids.pkl (a pickled dict {"left_hand": ids, "right_hand": ids},
778 SMPL-X vertex ids per hand in MANO vertex order) into the JSON the C++ loader reads
(core/body/smplx_loader.h, SmplxPaths::hand_ids). smplx_vert_segmentation.json is JSON already.

The pickle is unpickled with only numpy's array reconstruction allowed, so a tampered file cannot
run code. numpy only; run it with Debian's interpreter:
  /usr/bin/python3 scripts/smplx_pickles_to_json.py MANO_SMPLX_vertex_ids.pkl mano_smplx_vertex_ids.json
"""
import json
import pickle
import sys

import numpy as np

MANO_VERTICES = 778
# What a pickled dict of numpy integer arrays needs (protocol 2-5, Python 2 or 3 numpy).
ALLOWED = {(core + module, name) for core in ("numpy.core.", "numpy._core.")
           for module, name in [("multiarray", "_reconstruct"), ("multiarray", "scalar"), ("numeric", "_frombuffer")]}
ALLOWED |= {("numpy", "ndarray"), ("numpy", "dtype"), ("_codecs", "encode")}


class ArrayUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) not in ALLOWED:
            raise pickle.UnpicklingError("refusing to load %s.%s from the pickle" % (module, name))
        return super().find_class(module, name)


def convert(src, dst):
    try:
        with open(src, "rb") as f:
            data = ArrayUnpickler(f, encoding="latin1").load()  # latin1 reads Python 2 numpy pickles
    except (OSError, pickle.UnpicklingError, EOFError) as e:
        raise SystemExit("%s: %s" % (src, e))
    if not isinstance(data, dict):
        raise SystemExit("%s: expected a dict of vertex id arrays, got %s" % (src, type(data).__name__))
    out = {}
    for key in ("left_hand", "right_hand"):
        if key not in data:
            raise SystemExit("%s: key '%s' is missing (has: %s)" % (src, key, ", ".join(map(str, data))))
        ids = np.asarray(data[key])
        if ids.dtype.kind not in "iu" or ids.shape != (MANO_VERTICES,):
            raise SystemExit("%s: key '%s' must be %d integer ids, got %s %s" % (src, key, MANO_VERTICES,
                                                                                 ids.dtype, ids.shape))
        out[key] = ids.astype(np.int64).tolist()
    with open(dst, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: smplx_pickles_to_json.py MANO_SMPLX_vertex_ids.pkl OUT.json")
    convert(sys.argv[1], sys.argv[2])
