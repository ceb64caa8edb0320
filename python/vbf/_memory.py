"""How much memory the process can have, checked before work that needs much of it (a
sweep's or a grid's arrays, a spec's axis, a tolerance study's samples): refused at
once, with the remedy, rather than swapping or killed halfway through. It imports
nothing of vbf, so that any module can import it."""

from __future__ import annotations

import os
from pathlib import Path


def _available_memory() -> int | None:
    """Bytes of memory the process can have without swapping: Linux's MemAvailable (free
    pages elsewhere), or less under a container's memory limit; None where nothing can
    be read."""
    system = None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    system = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if system is None:
        try:
            system = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            pass
    limits = [x for x in (system, _cgroup_headroom(), _address_space_headroom()) if x is not None]
    return min(limits) if limits else None


def _address_space_headroom(status: str = "/proc/self/status") -> int | None:
    """Bytes of address space left under the process's limit (``ulimit -v``,
    RLIMIT_AS) beyond its current virtual size (VmSize); None without a limit or where
    either cannot be read."""
    try:
        import resource

        limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError, AttributeError):
        return None
    if limit == resource.RLIM_INFINITY or limit < 0:
        return None
    try:
        with open(status, encoding="ascii") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return max(limit - int(line.split()[1]) * 1024, 0)
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_headroom(proc: str = "/proc/self/cgroup", root: str = "/sys/fs/cgroup") -> int | None:
    """Bytes left under the memory limit of this process's cgroup (a container's limit,
    which MemAvailable does not see), cgroup v2 or v1; None without a limit or a cgroup."""
    try:
        with open(proc, encoding="ascii") as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        controllers, path = parts[1], parts[2].lstrip("/")
        if controllers == "":
            limit, usage = Path(root, path, "memory.max"), Path(root, path, "memory.current")
        elif "memory" in controllers.split(","):
            limit, usage = Path(root, "memory", path, "memory.limit_in_bytes"), Path(root, "memory", path, "memory.usage_in_bytes")
        else:
            continue
        try:
            text = limit.read_text().strip()
            if text != "max":
                return max(int(text) - int(usage.read_text()), 0)
        except (OSError, ValueError):
            continue
    return None


def require_memory(need: int, what: str, remedy: str) -> None:
    """MemoryError, before any work, when ``need`` bytes of new memory are more than
    the system has available: the operating system would hand them out lazily, and then
    swap or kill the process halfway through."""
    available = _available_memory()
    if available is not None and need > available:
        raise MemoryError(f"{what} need {need / 2**30:.1f} GiB in memory, more than the {available / 2**30:.1f} GiB available: {remedy}")
