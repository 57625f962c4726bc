"""Resident-memory readings of the current process (Linux /proc), for peak-memory measurement."""
from __future__ import annotations

__all__ = ["rss_mb", "peak_rss_mb", "reset_peak_rss"]


def _status_kb(field: str) -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return float(line.split()[1])
    return float("nan")


def rss_mb() -> float:
    """Current resident set size in MiB."""
    return _status_kb("VmRSS") / 1024.0


def peak_rss_mb() -> float:
    """Resident high-water mark in MiB (since start, or since :func:`reset_peak_rss`)."""
    return _status_kb("VmHWM") / 1024.0


def reset_peak_rss() -> bool:
    """Reset the high-water mark to the current RSS (Linux >= 4.0: write 5 to clear_refs).

    Returns False where that is not possible; the peak then counts from process start,
    which overstates the evaluation's own peak but never understates it.
    """
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False
