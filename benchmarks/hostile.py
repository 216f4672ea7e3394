"""The hostile inputs of `tests/test_hostile.py`, measured: exit code, wall and CPU time, peak memory.

The test asserts the bounds (CPU at most 10 s, peak at most 500 MB, exit 2 with one line for
input errors); this prints the figures behind them as a markdown table, for
docs/reliability.md. Each case runs `python -m uvtool` in a child with one thread and one
worker (the test's own runner).

    .venv/bin/python benchmarks/hostile.py
"""

import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT)]

import test_hostile as cases  # noqa: E402


def main():
    print("| case | exit | wall s | CPU s | peak MB | stderr |")
    print("|---|---|---|---|---|---|")
    for name in cases.CASES:
        with tempfile.TemporaryDirectory(prefix="uvtool-hostile-") as d:
            d = pathlib.Path(d)
            args, _, _ = cases._case_files(name, d)
            t0 = time.perf_counter()
            code, err, cpu, peak = cases.run_bounded(args, d)
            wall = time.perf_counter() - t0
            line = (err.strip().splitlines() or [""])[-1].replace(str(d) + "/", "")
            print(f"| {name} | {code} | {wall:.2f} | {cpu:.2f} | {peak:.0f} | {line} |", flush=True)


if __name__ == "__main__":
    main()
