"""Whether an ensemble fits in memory, checked before it allocates (not when the OS kills it)."""

from __future__ import annotations

import os

from divrepro.core.errors import UserError

SHARE = 0.8  # of the memory available now that one ensemble may plan to fill


def available_bytes() -> int | None:
    """MemAvailable (Linux), else the physical memory; None where neither can be read."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (OSError, ValueError, AttributeError):
        return None


def check_fits(members: int, per_member: int, what: str) -> None:
    """UserError when ``members`` x ``per_member`` bytes exceed SHARE of the available memory.

    The bound is said in the message: how many members would fit."""
    avail = available_bytes()
    if avail is None or per_member <= 0:
        return
    need, room = members * per_member, int(SHARE * avail)
    if need > room:
        fit = max(0, room // per_member)
        raise UserError(
            f"{what}: {members:,} seeds in one ensemble need about {need / 2**30:,.1f} GiB "
            f"({per_member / 2**20:,.1f} MiB each, mostly replay) and this machine has "
            f"{avail / 2**30:,.1f} GiB available, of which we plan to use {SHARE:.0%}: at most "
            f"{fit:,} seeds fit; train fewer at once (--seeds, --seed; the gridworld also "
            f"trains them one at a time with --no-batch)")
