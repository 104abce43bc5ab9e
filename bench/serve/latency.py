"""Latency of `chiaro serve` on its default scene: each change as the page
sends it (POST /api/render, then the colour and the chosen view's PNGs),
alternating perspective_correct and the shadow filter so every request is a
real change. Prints the median and the 90th percentile.

    python3 bench/serve/latency.py [--bin target/release/chiaro] [--threads 2] [--changes 30] [--view light_depth]
"""

import argparse
import json
import statistics
import subprocess
import time
import urllib.request


def post(url, body):
    req = urllib.request.Request(url, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req) as r:
        return json.load(r)


def get(url):
    with urllib.request.urlopen(url) as r:
        return r.read()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/chiaro")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--changes", type=int, default=30)
    ap.add_argument("--view", default="depth")
    args = ap.parse_args()
    proc = subprocess.Popen([args.bin, "serve", "--port", "0", "--threads", str(args.threads)], stdout=subprocess.PIPE, text=True)
    try:
        base = proc.stdout.readline().rsplit(" at ", 1)[1].strip()
        filters = ["pcf", "basic", "pcf-soft", "pcf"]
        render_ms, change_ms = [], []
        for i in range(args.changes + 2):
            edits = {"renderer.perspective_correct": i % 2 == 0, "renderer.shadow_map.type": filters[i % 4]}
            start = time.perf_counter()
            info = post(base + "api/render", {"edits": edits, "view": args.view})
            g = info["generation"]
            get(f"{base}api/view/color.png?gen={g}")
            get(f"{base}api/view/{args.view}.png?gen={g}&light=0")
            if i >= 2:  # two warm-up changes
                change_ms.append((time.perf_counter() - start) * 1e3)
                render_ms.append(info["render_ms"])
        q = lambda xs, p: sorted(xs)[min(len(xs) - 1, int(p * len(xs)))]
        print(f"{info['width']}x{info['height']}, {args.threads} threads, {args.changes} changes, view {args.view}")
        print(f"render (library): median {statistics.median(render_ms):.1f} ms, p90 {q(render_ms, 0.9):.1f} ms")
        print(f"change shown (render + both PNGs over HTTP): median {statistics.median(change_ms):.1f} ms, p90 {q(change_ms, 0.9):.1f} ms")
    finally:
        proc.terminate()
        proc.wait()


if __name__ == "__main__":
    main()
