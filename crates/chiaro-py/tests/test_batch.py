"""Jobs from Python: chiaro.JobRunner and chiaro.ray write what `chiaro batch` writes, byte for byte."""

import json
import os
import shutil
import subprocess

import pytest

import chiaro


def _write_jobs(tmp_path, root):
    """A jobs file: an orbit with passes and metadata on a textured glTF, two more jobs on it,
    a scene-file job, a bad line and a missing asset."""
    shutil.copy(root / "crates/chiaro-io/tests/data/gltf/BoxTextured/BoxTextured.glb", tmp_path / "box.glb")
    scene = os.path.relpath(root / "examples/primitives.toml", tmp_path)
    jobs = [
        {"scene": "box.glb", "output": "box/o_%04d.png", "orbit": 4, "width": 64, "height": 48,
         "passes": {"depth": "box/d_%04d.npy", "object_id": "box/id_%04d.npy"}, "metadata": "box/meta.jsonl"},
        {"scene": "box.glb", "output": "box/top.png", "view": "top", "width": 64, "height": 48},
        {"scene": scene, "output": "prim.png", "width": 64, "height": 48, "azimuth": 30},
        {"scene": "box.glb", "output": "box/ground.png", "ground": True, "width": 64, "height": 48},
    ]
    lines = [json.dumps(j) for j in jobs]
    lines.insert(2, '{"scene": ')
    lines.append(json.dumps({"scene": "missing.glb", "output": "m.png"}))
    path = tmp_path / "jobs.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path


def _tree(folder):
    """Every file's bytes; metadata lines without their timing (the one field that varies)."""
    out = {}
    for dirpath, _, files in os.walk(folder):
        for f in files:
            p = os.path.join(dirpath, f)
            data = open(p, "rb").read()
            if f.endswith(".jsonl"):
                rows = [json.loads(line) for line in data.decode().splitlines()]
                for r in rows:
                    assert r.pop("render_ms") >= 0
                data = rows
            out[os.path.relpath(p, folder)] = data
    return out


@pytest.fixture
def cli_batch(chiaro_bin, tmp_path, root):
    jobs = _write_jobs(tmp_path, root)
    r = subprocess.run([chiaro_bin, "batch", str(jobs), "-o", str(tmp_path / "cli")], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    assert "jobs.jsonl:3: error" in r.stderr and "jobs.jsonl:6: error" in r.stderr, r.stderr
    return jobs, _tree(tmp_path / "cli")


def test_job_runner_writes_what_the_cli_batch_writes(cli_batch, tmp_path):
    jobs, expected = cli_batch
    runner = chiaro.JobRunner(threads=2)
    out = tmp_path / "py"
    errors = []
    for i, line in enumerate(jobs.read_text().splitlines(), start=1):
        try:
            runner.run(line, str(jobs.parent), str(out))
        except chiaro.ChiaroError as e:
            errors.append((i, str(e)))
    assert [e[0] for e in errors] == [3, 6]
    assert "missing.glb" in errors[1][1]
    # Three jobs on box.glb in a row: one load; then the scene file; the missing asset fails its load.
    assert runner.loads == 4
    got = _tree(out)
    assert sorted(got) == sorted(expected)
    assert got == expected
    assert runner.files(jobs.read_text().splitlines()[0], str(jobs.parent))[:2] == ["box/o_0000.png", "box/d_0000.npy"]


ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    import chiaro.ray  # noqa: F401

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_writes_what_the_cli_batch_writes_and_skips_on_rerun(local_ray, cli_batch, tmp_path):
    import chiaro.ray

    jobs, expected = cli_batch
    out = tmp_path / "ray"
    summary = chiaro.ray.run_batch(str(jobs), str(out), concurrency=2, num_cpus=1)
    assert (summary["done"], summary["skipped"], summary["failed"]) == (4, 0, 2), summary
    assert summary["images"] == 7
    assert [line for line, _ in summary["errors"]] == [3, 6]
    assert _tree(out) == expected
    again = chiaro.ray.run_batch(str(jobs), str(out), concurrency=2, num_cpus=1)
    assert (again["done"], again["skipped"], again["failed"]) == (0, 4, 2), again


def test_ray_writes_to_an_fsspec_url(local_ray, cli_batch, tmp_path):
    import chiaro.ray

    pytest.importorskip("fsspec")
    jobs, expected = cli_batch
    out = tmp_path / "remote"
    summary = chiaro.ray.run_batch(str(jobs), "file://" + str(out), concurrency=1, num_cpus=1)
    assert summary["done"] == 4, summary
    got = _tree(out)
    # No temporaries left behind under any name.
    assert not [k for k in got if ".chiaro-" in k]
    assert got == expected
