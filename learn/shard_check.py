"""Shard integrity: what a dataset's manifest records about each finished shard, the checks
made against it, and their report.

When a shard has been renamed into place, `record` gives its size and SHA-256, which the
generator stores in the manifest's entry for the shard. `learn.dataset.check_shards` uses
`checksum_problem` on every shard the manifest lists and every shard a complete dataset must
have, before a dataset is shown, loaded (training, evaluation, re-encoding) or resumed. A shard
with no recorded checksum (a dataset made before checksums were recorded, or one put together
by hand) is checked for its structure instead: `zip_problem` (the zip opens, every member
decompresses with a good CRC), then `learn.dataset.read_shard` (the arrays' types and lengths).
Nothing here raises on a damaged file: damage is reported (`ShardCheck`), so that a resume can
relabel exactly those shards.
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


def has_checksum(info: object) -> bool:
    """Whether a manifest entry records a shard's checksum."""
    return isinstance(info, dict) and isinstance(info.get("sha256"), str)


def checksum_problem(path: Path, info: dict) -> str | None:
    """How an existing shard differs from its manifest entry (None: same size and SHA-256)."""
    size = Path(path).stat().st_size
    want = info.get("bytes")
    if isinstance(want, int) and size != want:
        return f"{size} bytes, {want} when it was written"
    if file_sha256(path) != info["sha256"]:
        return "its SHA-256 differs from the one recorded when it was written"
    return None


def zip_problem(path: Path) -> str | None:
    """What is wrong with a shard as a zip file (None when it opens and every member
    decompresses with a good CRC)."""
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
