"""Writing files so that a reader sees the old content or the new, never part of it.

The data goes to a temporary file in the target's directory (same file system, so the rename is
atomic), which is renamed over the target only once complete; on any error the temporary file
is removed and the target left as it was."""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def atomic_output(path, suffix: str = ".tmp", make_parents: bool = False) -> Iterator[str]:
    """The name of a temporary file to write `path`'s content to; renamed over `path` when the
    block ends without an exception, removed otherwise.

    `suffix` is the temporary file's ending, for writers that choose the format by it (OpenCV's
    imwrite, matplotlib's savefig) or append one (numpy's savez adds .npz to any other name)."""
    path = pathlib.Path(path)
    directory = path.parent.resolve()
    if make_parents:
        directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=directory)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; what we write are ordinary data files
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path, data: bytes) -> None:
    """Write `data` to `path` atomically, creating its directory, fsynced before the rename so
    that a crash just after it cannot leave an empty file under the new name."""
    with atomic_output(path, make_parents=True) as tmp, open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode())
