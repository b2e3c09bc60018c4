"""Files written whole or not at all.

Every output of the package and its scripts (videos, MJCF, figures, JSON, benchmark records)
is written to a temporary file beside its target and renamed over it only once complete
(``os.replace``, atomic on one file system). A writer that fails or is interrupted (an
exception, Ctrl-C, or SIGTERM where the command line turns it into an exit) removes its
temporary and leaves any older file under the asked name as it was. Existing files are
replaced on success.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_output", "write_text_atomic"]


@contextlib.contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (the same directory and suffix, so that writers
    that choose a format by the suffix keep it); rename it over ``path`` when the block ends
    normally, delete it when the block raises. The temporary is created at once, so an
    unwritable directory fails before any work is done.

    Raises:
        OSError: the directory cannot take a file (read-only, full, not a real directory),
            with the target named.
    """
    path = Path(path)
    try:
        fd, name = tempfile.mkstemp(
            prefix=f".{path.name[:80]}.", suffix=f".partial{path.suffix}", dir=path.parent
        )
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write {str(path)!r}: {exc.strerror}") from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp's 0600 made the mode a new file gets
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OSError(exc.errno, f"cannot write {str(path)!r}: {exc.strerror}") from None


def _umask() -> int:
    mask = os.umask(0)  # the only way to read it is to set it: done once, at import
    os.umask(mask)
    return mask


_UMASK = _umask()


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all (``atomic_output``)."""
    path = Path(path)
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return path
