"""Run a ``chiaro batch`` jobs file on a Ray cluster.

Each line of the jobs file is one job (see ``docs/batch.md``): the same
JSON object ``chiaro batch`` reads, rendered by the same engine, so the
files are byte for byte those of ``chiaro batch`` on one machine.

The jobs are read on the driver (line numbers are kept for the error
report), grouped by asset, and handed to Ray Data as one row per asset;
``map_batches`` runs them in a pool of actors, each of which keeps a
``chiaro.JobRunner`` (its renderer and thread pool) and loads each asset
once for all the jobs that name it. Outputs go to a local folder or to any
fsspec URL (``s3://bucket/prefix``), each file written under a temporary
name and renamed into place; a job whose files all exist is skipped.

Scenes and models are read by the workers: on a real cluster they must be
at the same path on every node (a shared file system).

    import ray, chiaro.ray
    ray.init(address="auto")          # or ray.init() for this machine
    summary = chiaro.ray.run_batch("jobs.jsonl", "out/", concurrency=8, num_cpus=4)

Install with ``pip install chiaro[ray]``.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
import uuid
from typing import Any, Dict, List, Optional

__all__ = ["run_batch", "read_jobs"]


def read_jobs(jobs_path: str) -> List[Dict[str, Any]]:
    """The jobs file's non-blank lines: ``{"line": N, "text": ...}``, N from 1."""
    with open(jobs_path, encoding="utf-8") as f:
        return [{"line": i + 1, "text": t} for i, t in enumerate(f.read().splitlines()) if t.strip()]


def _asset_key(text: str, jobs_dir: str) -> str:
    """The group a job belongs to: its scene and load options (a bad line is its own group)."""
    try:
        job = json.loads(text)
        scene = os.path.normpath(os.path.join(jobs_dir, str(job["scene"])))
        outside = job.get("allow-outside-paths", job.get("allow_outside_paths", False))
        memory = job.get("max-memory", job.get("max_memory"))
        return json.dumps([scene, outside, memory])
    except Exception:  # noqa: BLE001 - reported by the worker, with the engine's message
        return json.dumps(["unparsed", text])


def _is_url(path: str) -> bool:
    return "://" in path


class _Worker:
    """A Ray Data actor: one JobRunner, reused for every asset group it is given."""

    def __init__(self, jobs_dir: str, out: str, threads: int, force: bool, storage_options: Optional[dict]):
        from . import JobRunner

        self.runner = JobRunner(threads=threads)
        self.jobs_dir = jobs_dir
        self.out = out
        self.force = force
        self.fs = None
        if _is_url(out):
            import fsspec

            self.fs, self.root = fsspec.core.url_to_fs(out, **(storage_options or {}))

    def _exists(self, rel: str) -> bool:
        if self.fs is None:
            return os.path.isfile(os.path.join(self.out, rel))
        return self.fs.exists(self.root.rstrip("/") + "/" + rel)

    def _run(self, text: str) -> Dict[str, Any]:
        files = self.runner.files(text, self.jobs_dir)
        if not self.force and all(self._exists(f) for f in files):
            return {"status": "skipped", "views": 0}
        if self.fs is None:
            # Locally the engine writes each file under a temporary name and renames it.
            r = self.runner.run(text, self.jobs_dir, self.out)
            return {"status": "done", "views": r["views"]}
        with tempfile.TemporaryDirectory(prefix="chiaro-ray-") as local:
            r = self.runner.run(text, self.jobs_dir, local)
            for f in files:
                dest = self.root.rstrip("/") + "/" + f
                parent = dest.rsplit("/", 1)[0]
                self.fs.makedirs(parent, exist_ok=True)
                staged = f"{parent}/.{dest.rsplit('/', 1)[1]}.chiaro-{uuid.uuid4().hex}"
                self.fs.put_file(os.path.join(local, f), staged)
                self.fs.mv(staged, dest)
        return {"status": "done", "views": r["views"]}

    def __call__(self, batch: Dict[str, Any]) -> Dict[str, List[Any]]:
        from . import ChiaroError

        lines, statuses, views, errors = [], [], [], []
        for group in batch["group"]:
            for line, text in json.loads(str(group)):
                try:
                    r = self._run(text)
                    lines.append(line)
                    statuses.append(r["status"])
                    views.append(r["views"])
                    errors.append("")
                except (ChiaroError, ValueError, OSError) as e:
                    lines.append(line)
                    statuses.append("failed")
                    views.append(0)
                    errors.append(str(e))
        return {"line": lines, "status": statuses, "views": views, "error": errors}


def run_batch(
    jobs_path: str,
    out: str,
    *,
    concurrency: Optional[int] = None,
    num_cpus: float = 1,
    threads: Optional[int] = None,
    force: bool = False,
    storage_options: Optional[dict] = None,
    address: Optional[str] = None,
) -> Dict[str, Any]:
    """Renders every job of ``jobs_path`` into ``out`` (a folder or an fsspec URL) on Ray.

    ``concurrency`` actors (default: the cluster's CPUs / ``num_cpus``), each
    reserving ``num_cpus`` CPUs and rendering with ``threads`` threads
    (default ``num_cpus``). Starts a local Ray if none is running
    (``address`` is passed to ``ray.init``). Returns the summary: ``done``,
    ``skipped``, ``failed``, ``images``, ``seconds``, ``images_per_second`` and
    ``errors`` (a list of ``(line, message)``).
    """
    import ray

    if not ray.is_initialized():
        ray.init(address=address)
    jobs_dir = os.path.dirname(os.path.abspath(jobs_path))
    if not _is_url(out):
        out = os.path.abspath(out)
        os.makedirs(out, exist_ok=True)
    groups: Dict[str, List[Any]] = {}
    for job in read_jobs(jobs_path):
        groups.setdefault(_asset_key(job["text"], jobs_dir), []).append([job["line"], job["text"]])
    start = time.perf_counter()
    summary: Dict[str, Any] = {"done": 0, "skipped": 0, "failed": 0, "images": 0, "errors": []}
    if groups:
        if concurrency is None:
            cpus = int(ray.cluster_resources().get("CPU", 1))
            concurrency = max(1, int(cpus // max(num_cpus, 1)))
        concurrency = max(1, min(concurrency, len(groups)))
        rows = [{"group": json.dumps(g)} for g in groups.values()]
        ds = ray.data.from_items(rows, override_num_blocks=len(rows))
        results = ds.map_batches(
            _Worker,
            fn_constructor_kwargs={
                "jobs_dir": jobs_dir,
                "out": out,
                "threads": int(threads if threads is not None else max(1, int(num_cpus))),
                "force": force,
                "storage_options": storage_options,
            },
            batch_size=1,
            concurrency=concurrency,
            num_cpus=num_cpus,
        ).take_all()
        for r in sorted(results, key=lambda r: int(r["line"])):
            summary[str(r["status"])] += 1
            summary["images"] += int(r["views"])
            if r["status"] == "failed":
                summary["errors"].append((int(r["line"]), str(r["error"])))
    seconds = time.perf_counter() - start
    summary["seconds"] = seconds
    summary["images_per_second"] = summary["images"] / seconds if seconds > 0 else 0.0
    return summary
