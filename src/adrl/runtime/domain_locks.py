"""ROS domain ids held by file locks, in a folder only this user can write.

A launch that names no domain id takes a free one, held by an flock on a file per id for as long as the run
is on, so two runs on one machine never share a domain. The files live in this user's runtime folder
(``$XDG_RUNTIME_DIR/adrl/domains``, else ``/tmp/adrl-UID/domains``), made with mode 0700 and refused when
it is a link, another user's, or writable by others; a lock file is opened without following links and
never truncated, so nobody can make a launch write through a planted link (issue #33).
"""

from __future__ import annotations

import contextlib
import fcntl
import itertools
import os
import stat
from pathlib import Path

from ..errors import AdrlError

DOMAINS = range(1, 102)
"""The domain ids a launch may take (Fast DDS's usable range on one host, from 1)."""
_ROTATION = itertools.count()


class DomainLock:
    """One held domain id; ``close`` lets it go (the lock also goes with the process)."""

    def __init__(self, domain: int, fd: int) -> None:
        self.domain, self._fd = domain, fd

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


def lock_folder() -> Path:
    """This user's folder of domain locks, made (mode 0700) if missing; AdrlError in one line when it, or the
    folder it sits in, is a link, another user's, or open to others."""
    runtime = os.environ.get("XDG_RUNTIME_DIR", "")
    base = Path(runtime) / "adrl" if runtime else Path("/tmp") / f"adrl-{os.getuid()}"
    for folder in (base, base / "domains"):
        _private_folder(folder)
    return base / "domains"


def _private_folder(folder: Path) -> None:
    with contextlib.suppress(FileExistsError):
        folder.mkdir(mode=0o700)
    info = os.lstat(folder)
    if stat.S_ISLNK(info.st_mode) or not stat.S_ISDIR(info.st_mode):
        raise AdrlError(f"the domain lock folder {folder} is not a folder (a link or a file); remove it, or set "
                        f"XDG_RUNTIME_DIR to a folder of your own")
    if info.st_uid != os.getuid() or info.st_mode & 0o077:
        raise AdrlError(f"the domain lock folder {folder} is another user's or open to others (mode "
                        f"{stat.S_IMODE(info.st_mode):o}); accepted is a folder of your own with mode 700")


def acquire_domain(preferred: int | None) -> tuple[int, DomainLock | None]:
    """``preferred`` as it is (no lock), or a domain id no other adrl run of this user holds, with its lock."""
    if preferred is not None:
        return preferred, None
    folder = lock_folder()
    start = os.getpid() % 90 + next(_ROTATION)  # never the domain this process used last
    for offset in range(len(DOMAINS)):
        domain = DOMAINS[(start + offset) % len(DOMAINS)]
        try:
            fd = os.open(folder / f"{domain}.lock", os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
        except OSError:  # a link planted in its place (ELOOP), or not ours: never written through
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        return domain, DomainLock(domain, fd)
    raise AdrlError(f"no free ROS domain id in {DOMAINS.start}..{DOMAINS.stop - 1} (locks in {folder})")
