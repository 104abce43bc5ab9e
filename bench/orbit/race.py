"""Views per second for a 64-view orbit of a textured glTF model (issue 10's benchmark).

Renders 64 views at 512x512 with colour, depth and object id four ways, in one run:
one `chiaro render --orbit 64` process; 64 separate `chiaro render --azimuth A`
processes; `chiaro batch` on a jobs file of the 64 single views; and the same
jobs file through `chiaro.ray.run_batch` on a local Ray (when ray is installed).

    python bench/orbit/race.py [--chiaro target/release/chiaro] [--views 64] [--size 512]

Needs numpy, trimesh and pillow (to write the model) and, for the Ray row,
`pip install ./crates/chiaro-py[ray]`.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "pyrender"))
from race import make_model  # noqa: E402  (the textured PBR sphere of the pyrender benchmark)


def timed(fn):
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--chiaro", default="target/release/chiaro")
    ap.add_argument("--views", type=int, default=64)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    exe = os.path.abspath(a.chiaro)
    n, s = a.views, str(a.size)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        model, faces = make_model(tmp)
        size = ["--width", s, "--height", s, "--threads", str(a.threads)]
        run = lambda *args: subprocess.run([exe, *args], check=True, capture_output=True, cwd=tmp)  # noqa: E731
        rows = []
        (tmp / "orbit").mkdir()
        t = timed(lambda: run("render", str(model), "-o", "orbit/c.png", "--orbit", str(n), "--aov", "depth=orbit/d.npy",
                              "--aov", "object_id=orbit/id.npy", *size))
        rows.append(("one process, `chiaro render --orbit 64`", t))
        (tmp / "procs").mkdir()

        def procs():
            for i in range(n):
                az = str(360.0 * i / n)
                run("render", str(model), "-o", f"procs/c_{i:04d}.png", "--azimuth", az, "--aov", f"depth=procs/d_{i:04d}.npy",
                    "--aov", f"object_id=procs/id_{i:04d}.npy", *size)

        rows.append((f"{n} `chiaro render` processes", timed(procs)))
        jobs = tmp / "jobs.jsonl"
        lines = [json.dumps({"scene": model.name, "output": f"c_{i:04d}.png", "azimuth": 360.0 * i / n, "width": a.size,
                             "height": a.size, "passes": {"depth": f"d_{i:04d}.npy", "object_id": f"id_{i:04d}.npy"}})
                 for i in range(n)]
        jobs.write_text("\n".join(lines) + "\n")
        rows.append((f"`chiaro batch` of {n} single-view jobs", timed(lambda: run("batch", str(jobs), "-o", "batch",
                                                                                  "--threads", str(a.threads)))))
        for i in range(n):
            for f in (f"c_{i:04d}.png", f"d_{i:04d}.npy", f"id_{i:04d}.npy"):
                assert (tmp / "batch" / f).read_bytes() == (tmp / "procs" / f).read_bytes(), f
        try:
            import ray
            import chiaro.ray

            cpus = os.cpu_count() if a.threads == 0 else a.threads
            ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
            # Ray's start-up is not counted; its first task's actor start-up is.
            t = timed(lambda: chiaro.ray.run_batch(str(jobs), str(tmp / "ray"), concurrency=1, num_cpus=cpus))
            rows.append((f"the same jobs on a local Ray (1 actor, {cpus} threads)", t))
            for f in os.listdir(tmp / "batch"):
                assert (tmp / "ray" / f).read_bytes() == (tmp / "batch" / f).read_bytes(), f
            ray.shutdown()
        except ImportError:
            print("(ray not installed: no Ray row)")
    print(f"model: {faces} triangles, 3 textures 512^2; {n} views at {s}x{s}, colour + depth + object id")
    print("| how | seconds | views/s |")
    print("|---|---:|---:|")
    for name, t in rows:
        print(f"| {name} | {t:.2f} | {n / t:.1f} |")


if __name__ == "__main__":
    main()
