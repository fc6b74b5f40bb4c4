"""Shard integrity: what a dataset's manifest records about each finished shard, and the check
made against it before a dataset is shown, loaded (training, evaluation, re-encoding) or
resumed.

When a shard has been renamed into place, `record` gives its size and SHA-256, which the
generator stores in the manifest's entry for the shard. `check_dataset` then finds, for every
shard the manifest lists and every shard a complete dataset must have (`n_shards` of them), what
is wrong with it: missing, another size, another checksum. A shard with no recorded checksum (a
dataset made before checksums were recorded, or one put together by hand) is checked for its
structure instead: the zip opens, every member decompresses with a good CRC, and the arrays
have the expected types and lengths (`learn.dataset.read_shard`). Nothing here raises on a
damaged file: the damage is reported, so that a resume can relabel exactly those shards.
"""

from __future__ import annotations

import hashlib
import re
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from geometry.errors import InputError, Location

CHUNK = 1 << 20
MAX_LISTED = 20
"""Damaged shards named one by one in an error message; the rest are counted."""
SHARD_NAME = re.compile(r"shard-[0-9]{5}\.npz")


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def record(path: Path) -> dict:
    """What the manifest keeps of a shard just written: its size in bytes and its SHA-256."""
    path = Path(path)
    return {"bytes": path.stat().st_size, "sha256": file_sha256(path)}


def structure_problem(path: Path) -> str | None:
    """What is wrong with a shard's structure (None when its zip opens, every member
    decompresses with a good CRC and its arrays are well-formed)."""
    from learn.dataset import read_shard

    try:
        zf = zipfile.ZipFile(path)
    except (OSError, EOFError, ValueError, zipfile.BadZipFile) as exc:
        return f"not a readable zip file ({exc})"
    try:
        with zf:
            bad = zf.testzip()
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        return f"a member does not decompress ({exc})"
    if bad is not None:
        return f"member {bad} fails its CRC check"
    try:
        read_shard(path, with_images=False)
    except InputError as exc:
        return exc.message
    return None


def shard_problem(path: Path, info: dict | None) -> str | None:
    """What is wrong with one shard, given the manifest's entry for it (None: nothing)."""
    path = Path(path)
    if not path.is_file():
        return "missing"
    if not isinstance(info, dict) or not isinstance(info.get("sha256"), str):
        return structure_problem(path)
    size = path.stat().st_size
    want = info.get("bytes")
    if isinstance(want, int) and size != want:
        return f"{size} bytes, {want} when it was written"
    if file_sha256(path) != info["sha256"]:
        return "its SHA-256 differs from the one recorded when it was written"
    return None


@dataclass(frozen=True)
class Damage:
    """One damaged or missing shard and what is wrong with it."""

    name: str
    problem: str


@dataclass
class ShardCheck:
    """The result of `check_dataset`: the damaged shards, and those that had no checksum to
    compare with (checked for structure only)."""

    directory: Path
    damaged: list[Damage] = field(default_factory=list)
    unchecked: list[str] = field(default_factory=list)

    def raise_if_damaged(self) -> None:
        """InputError naming every damaged or missing shard (the first `MAX_LISTED`)."""
        if not self.damaged:
            return
        listed = "; ".join(f"{d.name}: {d.problem}" for d in self.damaged[:MAX_LISTED])
        more = len(self.damaged) - MAX_LISTED
        if more > 0:
            listed += f"; and {more} more"
        raise InputError(f"{len(self.damaged)} damaged or missing shard(s): {listed}. Rerun "
                         "the `dataset generate` command that made this dataset: it relabels "
                         "exactly these shards", Location(str(self.directory)))

    def unchecked_note(self) -> str | None:
        """A note for the user when some shards had no checksum (None when all had one)."""
        if not self.unchecked:
            return None
        return (f"{self.directory}: {len(self.unchecked)} shard(s) have no checksum in the "
                "manifest (made before checksums were recorded): checked that each opens and "
                "its arrays load instead; rerunning the `dataset generate` command that made "
                "the dataset records them")


def expected_shards(directory: Path, manifest: dict) -> list[str]:
    """The shard names to check: those the manifest lists, all `n_shards` of a complete
    dataset, and any shard file in the directory."""
    from learn.dataset import shard_name, shard_paths

    shards = manifest.get("shards")
    names = set(shards) if isinstance(shards, dict) else set()
    n = manifest.get("n_shards")
    if manifest.get("complete") and isinstance(n, int) and n >= 0:
        names |= {shard_name(k) for k in range(n)}
    names |= {p.name for p in shard_paths(directory)}
    return sorted(n for n in names if isinstance(n, str) and SHARD_NAME.fullmatch(n))


def check_dataset(directory: Path, manifest: dict) -> ShardCheck:
    """Check every shard of a dataset directory against its manifest (see the module doc)."""
    directory = Path(directory)
    shards = manifest.get("shards")
    shards = shards if isinstance(shards, dict) else {}
    check = ShardCheck(directory)
    for name in expected_shards(directory, manifest):
        info = shards.get(name)
        problem = shard_problem(directory / name, info)
        if problem is not None:
            check.damaged.append(Damage(name, problem))
        elif not (isinstance(info, dict) and isinstance(info.get("sha256"), str)):
            check.unchecked.append(name)
    return check
