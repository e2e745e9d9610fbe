#!/usr/bin/python3
"""Compares two `hoidini generate` output folders: every sample_*.glb and losses.csv byte for byte,
and every sample_*.json with the named fields removed (a refactor's check that only the fields it
meant to change did). Prints one line per file and exits 1 when any differs.

  scripts/compare_samples.py DIR_A DIR_B [--ignore provenance.request,object.mesh_units ...]
"""
import argparse
import json
import pathlib
import sys


def strip(doc, paths):
    for path in paths:
        node, keys = doc, path.split(".")
        for k in keys[:-1]:
            node = node.get(k) if isinstance(node, dict) else None
            if node is None:
                break
        if isinstance(node, dict):
            node.pop(keys[-1], None)
    return doc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--ignore", default="", help="comma-separated dotted JSON paths left out of the comparison")
    args = ap.parse_args()
    a, b = pathlib.Path(args.a), pathlib.Path(args.b)
    ignore = [p for p in args.ignore.split(",") if p]
    names = sorted({p.name for p in a.glob("sample_*")} | {p.name for p in b.glob("sample_*")} | {"losses.csv"})
    differ = False
    for name in names:
        fa, fb = a / name, b / name
        if not fa.exists() or not fb.exists():
            print(f"{name}: only in {'B' if not fa.exists() else 'A'}")
            differ = True
            continue
        if name.endswith(".json"):
            same = strip(json.loads(fa.read_text()), ignore) == strip(json.loads(fb.read_text()), ignore)
        else:
            same = fa.read_bytes() == fb.read_bytes()
        print(f"{name}: {'identical' if same else 'DIFFERENT'}")
        differ |= not same
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
