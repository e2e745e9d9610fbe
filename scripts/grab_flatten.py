#!/usr/bin/python3
"""Flattens GRAB sequences into plain .npz files the C++ GRAB reader can read (docs/grab.md).

A GRAB sequence (.npz) stores nested dicts (body, lhand, rhand, object, table, contact) as pickled
0-d object arrays, which a plain npy reader cannot read and which would run code if unpickled
blindly. This script unpickles them with only numpy's array reconstruction allowed (a file that
names any other callable is refused) and writes one plain .npz per sequence whose keys are the
dotted paths of the nested entries:

  body.params.transl (T, 3), body.params.global_orient, body.params.body_pose (T, 63),
  body.params.left_hand_pose, ..., body.vtemp, lhand.params.fullpose (T, 45), ...,
  object.params.transl, object.params.global_orient, object.object_mesh,
  table.params.transl, table.params.global_orient, table.table_mesh, contact.body (T, V),
  obj_name, motion_intent, sbj_id, gender, framerate, n_frames, n_comps, flatten_version.

Strings (names, mesh paths) become 1-D '<u4' arrays of Unicode code points, because the reader takes
numeric arrays only. Integers narrower than 32 bits and booleans become '<i4', float16 '<f4', and
big-endian arrays little-endian. contact.object (T, object vertices) is large and unused by the
reader; it is left out unless --keep-object-contact is given. The frames are not subsampled.

numpy only; run it with Debian's interpreter:
  /usr/bin/python3 scripts/grab_flatten.py GRAB/grab OUT          every s*/NAME.npz below GRAB/grab
  /usr/bin/python3 scripts/grab_flatten.py GRAB/grab/s1/mug_drink_1.npz out.npz
A folder keeps its relative layout under OUT. Exits 1 with one line per failing file.
"""
import argparse
import os
import pickle
import sys
import zipfile

import numpy as np

FLATTEN_VERSION = 1
# What pickled dicts of numpy arrays need (protocol 2-5, Python 2 or 3 numpy).
ALLOWED = {(core + module, name) for core in ("numpy.core.", "numpy._core.")
           for module, name in [("multiarray", "_reconstruct"), ("multiarray", "scalar"), ("numeric", "_frombuffer")]}
ALLOWED |= {("numpy", "ndarray"), ("numpy", "dtype"), ("_codecs", "encode")}
DROPPED_BY_DEFAULT = {"contact.object"}


class FlattenError(Exception):
    pass


class ArrayUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) not in ALLOWED:
            raise pickle.UnpicklingError("refusing to load %s.%s from the pickle" % (module, name))
        return super().find_class(module, name)


def read_entry(zf, member):
    """The value of one .npy member: a plain array, or the unpickled content of an object array."""
    with zf.open(member) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise FlattenError("%s: unsupported .npy version %s" % (member, version))
        if not dtype.hasobject:
            data = np.frombuffer(f.read(), dtype=dtype, count=int(np.prod(shape, dtype=np.int64)))
            return data.reshape(shape, order="F" if fortran else "C")
        try:
            obj = ArrayUnpickler(f, encoding="latin1").load()  # latin1 reads Python 2 numpy pickles
        except (pickle.UnpicklingError, EOFError, AttributeError, ValueError, TypeError) as e:
            raise FlattenError("%s: %s" % (member, e))
    if isinstance(obj, np.ndarray) and obj.dtype.hasobject and obj.shape == ():
        return obj.item()
    return obj


def to_plain(key, value):
    """A numeric numpy array the C++ reader accepts, or None to skip the value."""
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8")
    if isinstance(value, str):
        return np.array([ord(c) for c in value], dtype="<u4")
    a = np.asarray(value)
    if a.dtype.hasobject:
        if a.shape == ():
            return to_plain(key, a.item())
        raise FlattenError("%s: an object array of shape %s cannot be flattened" % (key, a.shape))
    if a.dtype.kind in "US":
        if a.shape != ():
            raise FlattenError("%s: a string array of shape %s cannot be flattened" % (key, a.shape))
        return to_plain(key, a.item())
    if a.dtype.kind == "b" or (a.dtype.kind in "iu" and a.dtype.itemsize < 4):
        return a.astype("<i4")
    if a.dtype.kind == "f" and a.dtype.itemsize < 4:
        return a.astype("<f4")
    if a.dtype.kind not in "iuf" or a.dtype.itemsize not in (4, 8):
        raise FlattenError("%s: dtype %s is not supported" % (key, a.dtype))
    return a.astype(a.dtype.newbyteorder("<"), order="C")  # keeps 0-d scalars 0-d


def flatten_value(prefix, value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str) or "." in k or not k:
                raise FlattenError("%s: key %r cannot be flattened" % (prefix or "top level", k))
            flatten_value(prefix + "." + k if prefix else k, v, out)
        return
    plain = to_plain(prefix, value)
    if plain is not None:
        out[prefix] = plain


def flatten_file(src, dst, keep_object_contact=False):
    try:
        zf = zipfile.ZipFile(src)
    except (OSError, zipfile.BadZipFile) as e:
        raise FlattenError("%s: not a readable .npz (%s)" % (src, e))
    out = {}
    with zf:
        for member in zf.namelist():
            if not member.endswith(".npy"):
                continue
            try:
                flatten_value(member[:-4], read_entry(zf, member), out)
            except FlattenError as e:
                raise FlattenError("%s: %s" % (src, e))
    if "flatten_version" in out:
        raise FlattenError("%s: already flattened" % src)
    if "body" not in {k.split(".")[0] for k in out}:
        raise FlattenError("%s: no 'body' entry; not a GRAB sequence" % src)
    if not keep_object_contact:
        for k in DROPPED_BY_DEFAULT:
            out.pop(k, None)
    out["flatten_version"] = np.array(FLATTEN_VERSION, dtype="<i4")
    os.makedirs(os.path.dirname(os.path.abspath(dst)), exist_ok=True)
    tmp = dst + ".partial.npz"
    np.savez_compressed(tmp, **out)
    os.replace(tmp, dst)
    return sorted(out)


def sequences(folder):
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        for name in sorted(files):
            if name.endswith(".npz"):
                yield os.path.relpath(os.path.join(root, name), folder)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("src", help="a GRAB .npz sequence or a folder of them")
    ap.add_argument("dst", help="the flattened .npz, or the output folder when src is a folder")
    ap.add_argument("--keep-object-contact", action="store_true", help="also write contact.object")
    args = ap.parse_args()
    if os.path.isdir(args.src):
        pairs = [(os.path.join(args.src, rel), os.path.join(args.dst, rel)) for rel in sequences(args.src)]
        if not pairs:
            sys.exit("%s: no .npz file in the folder" % args.src)
    elif os.path.isfile(args.src):
        pairs = [(args.src, args.dst)]
    else:
        sys.exit("%s: no such file or folder" % args.src)
    failed = 0
    for src, dst in pairs:
        try:
            flatten_file(src, dst, args.keep_object_contact)
        except FlattenError as e:
            print(e, file=sys.stderr)
            failed += 1
    print("flattened %d of %d sequences" % (len(pairs) - failed, len(pairs)))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
