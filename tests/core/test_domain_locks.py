"""Domain locks live in a folder only this user can write, and a link planted there is never written through."""

from __future__ import annotations

import os
import stat

import pytest

from adrl.errors import AdrlError
from adrl.runtime.domain_locks import DOMAINS, acquire_domain, lock_folder


@pytest.fixture
def runtime_dir(tmp_path, monkeypatch):
    folder = tmp_path / "run-user"
    folder.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(folder))
    return folder


def test_the_locks_are_in_this_users_private_folder(runtime_dir):
    domain, lock = acquire_domain(None)
    try:
        folder = runtime_dir / "adrl" / "domains"
        assert lock_folder() == folder
        for path in (runtime_dir / "adrl", folder):
            info = os.lstat(path)
            assert stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid() and stat.S_IMODE(info.st_mode) == 0o700
        assert stat.S_IMODE(os.lstat(folder / f"{domain}.lock").st_mode) & 0o077 == 0
        again, other = acquire_domain(None)  # held: another run gets another id
        assert again != domain
        other.close()
    finally:
        lock.close()


def test_a_link_planted_as_a_lock_file_is_not_followed_nor_truncated(runtime_dir, tmp_path):
    precious = tmp_path / "precious.txt"
    precious.write_text("data already recorded\n")
    folder = lock_folder()
    free = DOMAINS[-1]
    for domain in DOMAINS:
        if domain != free:
            (folder / f"{domain}.lock").symlink_to(precious)
    domain, lock = acquire_domain(None)
    lock.close()
    assert domain == free
    assert precious.read_text() == "data already recorded\n"


@pytest.mark.parametrize("planted", ["link", "open to others"])
def test_a_lock_folder_that_is_a_link_or_open_to_others_is_refused_in_one_line(runtime_dir, tmp_path, planted):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir(mode=0o700)
    if planted == "link":
        (runtime_dir / "adrl").symlink_to(elsewhere, target_is_directory=True)
    else:
        (runtime_dir / "adrl").mkdir(mode=0o700)
        os.chmod(runtime_dir / "adrl", 0o777)
    with pytest.raises(AdrlError) as refused:
        acquire_domain(None)
    message = str(refused.value)
    assert "\n" not in message and str(runtime_dir / "adrl") in message
    assert ("not a folder" in message) if planted == "link" else ("mode 777" in message and "mode 700" in message)
    assert not any(elsewhere.iterdir()), "nothing was made through the link"


def test_a_named_domain_takes_no_lock(runtime_dir):
    assert acquire_domain(42) == (42, None)
