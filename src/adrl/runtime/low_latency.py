"""Keep this machine's CPUs out of deep idle states while a distributed run is on (opt-in: ``low_latency``).

A lockstep step is a chain of short pieces of work in different processes, each woken by a message
after a few hundred microseconds of waiting. On an idle-halting CPU (a virtual machine's ``haltpoll``,
a laptop's C-states) a process that just woke runs its first microseconds several times slower: measured
here, a 2 us piece of Python took 24 us after a 600 us sleep, and 3.8 us with the request below held
(docs/design.md, "Distributed speed"). The Linux PM QoS interface (Documentation/power/pm_qos_interface.rst)
takes a CPU wake-up latency bound from any process that holds ``/dev/cpu_dma_latency`` open with the
bound written to it; with 0 the idle governor only polls. The bound lasts while the file is open, and the
kernel drops it when the process exits, however it exits. The price: idle CPUs spin instead of sleeping.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from contextlib import contextmanager

CPU_LATENCY_FILE = "/dev/cpu_dma_latency"
LATENCY_BOUND_US = 0
"""Microseconds a CPU may take to wake: 0 keeps every idle CPU polling."""


def current_bound_us(path: str = CPU_LATENCY_FILE) -> int:
    """The bound the kernel applies now: the smallest of every open request (2,000,000,000: none)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        (value,) = struct.unpack("i", os.read(fd, 4))
    finally:
        os.close(fd)
    return int(value)


@contextmanager
def cpu_latency_request(wanted: bool, path: str = CPU_LATENCY_FILE) -> Iterator[str | None]:
    """Hold a wake-up latency bound of LATENCY_BOUND_US for the block, when ``wanted``.

    Yields what happened, one line for the user (None when not wanted): the bound held, or why it could
    not be (no such file, not root); a run goes on either way, only its speed differs."""
    if not wanted:
        yield None
        return
    try:
        fd = os.open(path, os.O_WRONLY)
    except OSError as err:
        yield (f"low_latency: could not open {path} ({err.strerror}); the run goes on with the CPUs' usual "
               f"idle states (it needs root and a Linux kernel with PM QoS)")
        return
    try:
        os.write(fd, struct.pack("i", LATENCY_BOUND_US))
        yield f"low_latency: CPU wake-up latency held at {LATENCY_BOUND_US} us ({path}) while the run is on"
    finally:
        os.close(fd)
