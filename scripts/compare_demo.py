#!/usr/bin/env python3
"""Check that `make demo` writes the same outputs at two revisions (for refactors).

    python3 scripts/compare_demo.py BASE_REV [--head REV] [--keep DIR]

Clones the repository twice into a temporary folder (or DIR), runs `make demo` in each
(each installs its own .venv), and compares every file under out/: byte for byte, except
JSON reports, which are compared with their "timings" removed (wall-clock times differ from
run to run). Prints one line per file and exits 1 if any differs or is missing.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _strip_timings(obj):
    if isinstance(obj, dict):
        return {k: _strip_timings(v) for k, v in obj.items() if k != "timings"}
    if isinstance(obj, list):
        return [_strip_timings(v) for v in obj]
    return obj


def same(a, b):
    if a.suffix == ".json":
        return _strip_timings(json.loads(a.read_text())) == _strip_timings(json.loads(b.read_text()))
    return a.read_bytes() == b.read_bytes()


def demo(rev, folder):
    subprocess.run(["git", "clone", "-q", str(ROOT), str(folder)], check=True)
    subprocess.run(["git", "-C", str(folder), "checkout", "-q", rev], check=True)
    subprocess.run(["make", "demo"], cwd=folder, check=True, stdout=subprocess.DEVNULL)
    return folder / "out"


def compare(out_a, out_b):
    """Lines describing each file, and whether all are the same."""
    files = sorted({p.relative_to(out_a) for p in out_a.rglob("*") if p.is_file()} |
                   {p.relative_to(out_b) for p in out_b.rglob("*") if p.is_file()})
    lines, ok = [], True
    for rel in files:
        a, b = out_a / rel, out_b / rel
        if not (a.is_file() and b.is_file()):
            lines.append(f"MISSING {rel} ({'base' if not a.is_file() else 'head'})")
            ok = False
        elif same(a, b):
            lines.append(f"same    {rel}")
        else:
            lines.append(f"DIFFERS {rel}")
            ok = False
    return lines, ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base")
    ap.add_argument("--head", default="HEAD")
    ap.add_argument("--keep", type=pathlib.Path, default=None, help="work in this folder and keep it")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or pathlib.Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        out_a = demo(args.base, work / "base")
        out_b = demo(args.head, work / "head")
        lines, ok = compare(out_a, out_b)
    print("\n".join(lines))
    print(f"{sum(ln.startswith('same') for ln in lines)} of {len(lines)} demo outputs identical "
          f"({args.base} vs {args.head})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
