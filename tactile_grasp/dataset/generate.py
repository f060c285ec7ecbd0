"""Generate a data set: expand the sweep, render shards in parallel, write, resume.

:func:`generate_dataset` is the one verb. It expands the :class:`SweepSpec`, cuts the
samples into fixed-size shards, writes the manifest first (spec, source description,
tables, shard list), then renders the missing shards with the chosen backend and
writes each one atomically, recording its checksum in the manifest (rewritten at
most every ``MANIFEST_INTERVAL_S`` and when the call ends, also on errors). Shard contents depend only on the spec and the source, so the same seed gives
bitwise identical shards whatever the number of workers or the backend.

Resume (calling it again on the same directory with the same spec and source):

- a shard recorded in the manifest is verified against its checksum (its arrays are
  re-read and hashed); valid ones are kept;
- a shard file that exists but is not yet recorded (the run died between the rename
  and the manifest update) is verified against its own stored checksum and its
  split/start/count, then adopted;
- leftover temporary files (``*.tmp-<pid>``) of a killed run are deleted;
- a recorded shard that is **corrupt, truncated or missing** is, by default
  (``on_corrupt="regenerate"``), deleted and rendered again, and reported: a warning
  on stderr naming the file and the reason, and its name in
  :attr:`GenerationResult.regenerated`. With ``on_corrupt="raise"`` the run stops
  with :class:`~tactile_grasp.exceptions.CorruptShardError` naming the file. It is
  never skipped silently. Regenerating reproduces the original bits (determinism).
- a directory holding a different data set (other spec, source or shard list) is
  refused with :class:`~tactile_grasp.exceptions.ConfigurationError`; so is a
  directory another live generator is writing (``.lock`` holds its pid; the lock of
  a killed run is stale and taken over).

So an interrupted run (killed, a worker raised, or stopped by ``max_shards``) loses
at most the shards in flight, and a resumed run neither duplicates nor loses one.
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .._checks import check_name
from .._io import naming_file
from ..exceptions import ConfigurationError, CorruptShardError, InputError
from .backends import BACKENDS, import_ray, run_tasks
from .spec import SPLITS, SampleSpec, ShardPlan, SweepSpec, expand_sweep, plan_shards
from .store import (
    FORMAT,
    MANIFEST,
    read_manifest,
    read_shard,
    write_json_atomic,
    write_shard,
)
from .worker import Tables

__all__ = ["GenerationResult", "generate_dataset", "build_manifest", "CORRUPT_POLICIES"]

CORRUPT_POLICIES = ("regenerate", "raise")
#: The manifest is rewritten at most this often while shards complete [s] (and always
#: at the end, also on errors); shards written in between are adopted on resume.
MANIFEST_INTERVAL_S = 1.0


@dataclass(frozen=True)
class GenerationResult:
    """What a call of :func:`generate_dataset` did.

    Attributes:
        out_dir: the data set directory.
        complete: every shard of the spec is on disk and recorded.
        frames_total: frames in the whole data set (all shards of the spec).
        frames_generated: frames rendered by this call.
        shards_total: shards in the spec.
        generated: names of the shards rendered by this call.
        kept: names of valid shards found on disk and kept.
        adopted: valid shard files found on disk but not yet in the manifest.
        regenerated: ``(name, reason)`` of corrupt/missing shards rendered again.
        elapsed_s: wall time of this call [s].
        frames_per_s: ``frames_generated / render time`` [1/s] (0 when none).
        counts: frames per split and object of the whole data set (planned),
            ``{split: {object: n}}``.
        backend: backend used; workers: number of workers.
        shards_written: shards on disk and recorded after this call (kept, adopted and
            generated ones: ``shards_total`` when ``complete``).
        frames_written: frames in those shards.
        counts_written: frames per split and object in those shards (every split and
            object of ``counts``, 0 where none is written yet).
    """

    out_dir: str
    complete: bool
    frames_total: int
    frames_generated: int
    shards_total: int
    generated: tuple[str, ...]
    kept: tuple[str, ...]
    adopted: tuple[str, ...]
    regenerated: tuple[tuple[str, str], ...]
    elapsed_s: float
    frames_per_s: float
    counts: dict = field(default_factory=dict)
    backend: str = "process"
    workers: int = 1
    shards_written: int = 0
    frames_written: int = 0
    counts_written: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "out_dir": self.out_dir,
            "complete": self.complete,
            "frames_total": self.frames_total,
            "frames_generated": self.frames_generated,
            "shards_total": self.shards_total,
            "shards_generated": len(self.generated),
            "shards_kept": len(self.kept),
            "shards_adopted": list(self.adopted),
            "shards_regenerated": [{"name": n, "reason": r} for n, r in self.regenerated],
            "elapsed_s": self.elapsed_s,
            "frames_per_s": self.frames_per_s,
            "counts": self.counts,
            "shards_written": self.shards_written,
            "frames_written": self.frames_written,
            "counts_written": self.counts_written,
            "backend": self.backend,
            "workers": self.workers,
        }


def _tables(spec: SweepSpec, source) -> Tables:
    objects = spec.objects if spec.objects is not None else tuple(source.object_names)
    surfaces = [f"{o}/{s.name}" for o in objects for s in source.surfaces(o)]
    return Tables(objects, surfaces, spec.faults)


def build_manifest(spec: SweepSpec, source, samples, plans, tables: Tables) -> dict:
    """The manifest of a data set before any shard is written."""
    counts: dict[str, Counter] = {s: Counter() for s in spec.splits}
    for s in samples:
        counts[s.split][s.object_name] += 1
    shards = []
    by_split = {s: [x for x in samples if x.split == s] for s in spec.splits}
    for p in plans:
        chunk = by_split[p.split][p.start : p.start + p.count]
        shards.append(
            {
                "name": p.name,
                "file": f"{p.name}.h5",
                "split": p.split,
                "start": p.start,
                "count": p.count,
                "frames_per_object": dict(Counter(x.object_name for x in chunk)),
                "sha256": None,
            }
        )
    return {
        "format": FORMAT,
        "spec": spec.to_dict(),
        "source": source.describe(),
        "class_names": list(source.class_names),
        "tables": tables.as_dict(),
        "splits": {s: len(by_split[s]) for s in spec.splits},
        "counts": {s: dict(sorted(c.items())) for s, c in counts.items()},
        "frames_total": len(samples),
        "shards": shards,
        "complete": False,
    }


_IDENTITY_KEYS = ("spec", "source", "class_names", "tables", "splits")


def _same_dataset(old: dict, new: dict) -> str | None:
    for key in _IDENTITY_KEYS:
        a, b = old.get(key), new.get(key)
        if a != b:
            if isinstance(a, dict) and isinstance(b, dict):  # name the fields
                keys = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
                return ", ".join(f"{key}.{k} (there {a.get(k)!r}, now {b.get(k)!r})" for k in keys)
            return key
    strip = [{k: v for k, v in s.items() if k != "sha256"} for s in old.get("shards", [])]
    fresh = [{k: v for k, v in s.items() if k != "sha256"} for s in new["shards"]]
    return None if strip == fresh else "shards"


def _default_source(spec: SweepSpec):
    from .simulator import SimulatorSource

    return SimulatorSource(pad=spec.pad)


def generate_dataset(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    source=None,
    workers: int = 1,
    backend: str = "process",
    max_shards: int | None = None,
    on_corrupt: str = "regenerate",
    progress: bool = True,
    ray_address: str | None = None,
    executor=None,
) -> GenerationResult:
    """Generate (or resume) the data set of ``spec`` in ``out_dir``.

    Args:
        spec: the sweep.
        out_dir: data set directory (created if needed).
        source: frame source (default: the tactile pad simulator on the catalogue,
            :class:`~tactile_grasp.dataset.simulator.SimulatorSource` for ``spec.pad``).
        workers: worker processes (``process``) or Ray CPUs (``ray``), >= 1.
        backend: ``"process"`` or ``"ray"``.
        max_shards: render at most this many shards in this call, then stop
            (``complete`` is False until a later call finishes); ``None``: all.
        on_corrupt: ``"regenerate"`` (default) or ``"raise"``; see the module doc.
        progress: show a tqdm progress bar (frames) on stderr.
        ray_address: Ray cluster address for ``backend="ray"``.
        executor: an existing process pool to render with (``backend="process"``;
            see :func:`~tactile_grasp.dataset.backends.make_process_pool`).

    Raises:
        InputError: ``spec`` is no :class:`SweepSpec`, ``out_dir`` an existing file.
        UnknownNameError: unknown object, backend or policy names.
        OptionalDependencyError: ``backend="ray"`` without ray installed (before
            anything is written).
        ConfigurationError: ``out_dir`` holds a different data set.
        CorruptShardError: a corrupt shard with ``on_corrupt="raise"``.
        DataError: a shard failed to render (shards finished before stay valid).
    """
    t_start = time.perf_counter()
    if not isinstance(spec, SweepSpec):
        raise InputError("spec", spec, "a SweepSpec (SweepSpec.from_dict for a dict)")
    if not isinstance(out_dir, (str, os.PathLike)) or not str(out_dir):
        raise InputError("out_dir", out_dir, "a directory path")
    if Path(out_dir).exists() and not Path(out_dir).is_dir():
        raise InputError("out_dir", str(out_dir), "a directory, not an existing file")
    check_name("on_corrupt", on_corrupt, CORRUPT_POLICIES)
    check_name("backend", backend, BACKENDS)  # before anything is written
    if backend == "ray":  # nor a progress bar started: the extra may be missing
        import_ray()
    if max_shards is not None and (
        isinstance(max_shards, bool) or not isinstance(max_shards, int) or max_shards < 0
    ):
        raise InputError("max_shards", max_shards, "None or an integer >= 0")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        # before the manifest is written (the backend refused it after)
        raise InputError("workers", workers, "an integer >= 1")
    source = _default_source(spec) if source is None else source
    pad_name = source.describe().get("pad", {}).get("name")
    if spec.pad is not None and pad_name != spec.pad:
        raise ConfigurationError(f"spec.pad is {spec.pad!r} but the source renders {pad_name!r}")
    if spec.pad is None and pad_name:
        spec = replace(spec, pad=pad_name)  # the manifest names the pad explicitly
    samples = expand_sweep(spec, source)
    if not samples:
        raise InputError("spec", spec, "a sweep with at least one sample")
    plans = plan_shards(samples, spec.shard_size)
    tables = _tables(spec, source)
    manifest = build_manifest(spec, source, samples, plans, tables)

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with _DirectoryLock(out):
        return _generate(
            spec, out, source, samples, plans, tables, manifest, t_start,
            workers=workers, backend=backend, max_shards=max_shards, on_corrupt=on_corrupt,
            progress=progress, ray_address=ray_address, executor=executor,
        )  # fmt: skip


class _DirectoryLock:
    """``<out>/.lock`` holding the writer's pid; a stale lock (dead pid) is taken over."""

    def __init__(self, directory: Path):
        self.path = directory / ".lock"

    def __enter__(self):
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid = int(self.path.read_text().strip() or "0")
                except (OSError, ValueError):
                    pid = 0
                if pid and pid != os.getpid() and _alive(pid):
                    raise ConfigurationError(
                        f"{self.path.parent} is being written by process {pid} "
                        f"(remove {self.path} if that is not a generator)"
                    ) from None
                self.path.unlink(missing_ok=True)  # stale: its writer died
                continue
            try:
                with os.fdopen(fd, "w") as fh:
                    fh.write(str(os.getpid()))
            except OSError as exc:  # a full disk: no empty lock left, the file named
                self.path.unlink(missing_ok=True)
                raise naming_file(exc, self.path) from exc
            return self
        raise ConfigurationError(f"cannot lock {self.path}")  # pragma: no cover

    def __exit__(self, *exc):
        self.path.unlink(missing_ok=True)
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's live process
        return True
    return True


def _generate(
    spec, out, source, samples, plans, tables, manifest, t_start, *, workers, backend,
    max_shards, on_corrupt, progress, ray_address, executor,
) -> GenerationResult:  # fmt: skip
    manifest_path = out / MANIFEST
    if manifest_path.exists():
        old = read_manifest(out)
        differs = _same_dataset(old, manifest)
        if differs:
            raise ConfigurationError(
                f"{out} holds a different data set ({differs} differs); "
                "use another output directory or the same settings"
            )
        manifest["shards"] = old["shards"]
    elif any(out.glob("*.h5")):
        raise ConfigurationError(f"{out} holds shard files but no {MANIFEST}; refusing to mix")
    for tmp in out.glob("*.tmp-*"):
        tmp.unlink()

    kept, adopted, regenerated, todo = [], [], [], []
    for entry, plan in zip(manifest["shards"], plans):
        path = out / entry["file"]
        if entry["sha256"] is not None:
            try:
                read_shard(path, entry["sha256"])
                kept.append(plan.name)
                continue
            except CorruptShardError as exc:
                if on_corrupt == "raise":
                    raise
                warnings.warn(f"dataset: regenerating {exc}", stacklevel=2)
                regenerated.append((plan.name, exc.reason))
                entry["sha256"] = None
                if path.exists():
                    path.unlink()
        elif path.exists():
            try:
                arrays = read_shard(path)
                ok = _matches(arrays.arrays, plan)
            except CorruptShardError:
                ok = False
            if ok:
                entry["sha256"] = arrays.checksum
                adopted.append(plan.name)
                continue
            path.unlink()
        todo.append(plan)
    write_json_atomic(manifest_path, manifest)

    if max_shards is not None:
        todo = todo[:max_shards]
    by_split: dict[str, list[SampleSpec]] = {s: [] for s in SPLITS}
    for s in samples:
        by_split[s.split].append(s)
    tasks = [(p, by_split[p.split][p.start : p.start + p.count]) for p in todo]
    entries = {e["name"]: e for e in manifest["shards"]}

    generated: list[str] = []
    frames_generated = 0
    bar = None
    if progress and tasks:
        from tqdm import tqdm

        bar = tqdm(total=sum(p.count for p in todo), unit="frame", desc="dataset", file=sys.stderr)
    t_render = last_write = time.perf_counter()
    try:
        for plan, arrays in run_tasks(
            source,
            tasks,
            tables,
            backend=backend,
            workers=workers,
            ray_address=ray_address,
            executor=executor,
        ):
            checksum = write_shard(
                out / entries[plan.name]["file"],
                arrays,
                {"name": plan.name, "split": plan.split, "start": plan.start},
            )
            entries[plan.name]["sha256"] = checksum
            if time.perf_counter() - last_write >= MANIFEST_INTERVAL_S:
                write_json_atomic(manifest_path, manifest)
                last_write = time.perf_counter()
            generated.append(plan.name)
            frames_generated += plan.count
            if bar is not None:
                bar.update(plan.count)
    finally:
        if bar is not None:
            bar.close()
        complete = all(e["sha256"] is not None for e in manifest["shards"])
        manifest["complete"] = complete
        write_json_atomic(manifest_path, manifest)
    render_s = time.perf_counter() - t_render
    written = [e for e in manifest["shards"] if e["sha256"] is not None]
    counts_written = {
        split: {obj: 0 for obj in per_obj} for split, per_obj in manifest["counts"].items()
    }
    for e in written:
        for obj, n in e["frames_per_object"].items():
            counts_written[e["split"]][obj] += n
    return GenerationResult(
        out_dir=str(out),
        complete=complete,
        frames_total=len(samples),
        frames_generated=frames_generated,
        shards_total=len(plans),
        generated=tuple(generated),
        kept=tuple(kept),
        adopted=tuple(adopted),
        regenerated=tuple(regenerated),
        elapsed_s=time.perf_counter() - t_start,
        frames_per_s=frames_generated / render_s if frames_generated and render_s > 0 else 0.0,
        counts=manifest["counts"],
        backend=backend,
        workers=workers,
        shards_written=len(written),
        frames_written=sum(e["count"] for e in written),
        counts_written=counts_written,
    )


def _matches(arrays: dict, plan: ShardPlan) -> bool:
    idx = arrays.get("sample/index")
    return (
        idx is not None
        and len(idx) == plan.count
        and bool(np.array_equal(idx, np.arange(plan.start, plan.start + plan.count)))
    )
