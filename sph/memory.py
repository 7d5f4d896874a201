"""glibc's malloc and the solver's large, short-lived arrays.

A pass allocates its pair arrays (indices, r, e, W, dW/dr, g, psi: 19-20 pairs
per particle) and the pressure system, and frees them at the end of the pass; the
next pass asks for the same sizes again. glibc serves a block above its mmap
threshold (128 kB, raised to the size of each freed mapped block up to 32 MB) with a
fresh mapping and unmaps it on free, and trims freed memory from the top of the heap;
either way the next pass's arrays are faulted in and zeroed page by page by the
kernel. At 10^5 particles that was 2.0-2.5 s of system time in 8 passes, and at
10^6 every pair array is above 32 MB. Keeping freed memory in the heap makes a pass
at 10^5 particles 13-17% cheaper, and one at 10^6 markedly cheaper. The price: the process keeps its
high-water mark until it exits (a whole Zhou run at 5,600 particles peaked at 488 MB
against 353 MB; 5 steps at 10^6 at 8.4 against 8.2 GB)."""
import ctypes
import os
import platform

M_TRIM_THRESHOLD, M_TOP_PAD, M_MMAP_THRESHOLD = -1, -2, -3  # glibc's mallopt parameters
MMAP_THRESHOLD = 2**30  # glibc before 2.35 refuses more than 32 MB: MMAP_THRESHOLD_FALLBACK
MMAP_THRESHOLD_FALLBACK = 2**25
TRIM_THRESHOLD = 2**31 - 1  # mallopt takes an int
TOP_PAD = 2**26
# the environment settings by which glibc (and so the user) already decides this
GLIBC_MALLOC_ENV = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_")


def _user_decides():
    return (any(name in os.environ for name in GLIBC_MALLOC_ENV)
            or "glibc.malloc." in os.environ.get("GLIBC_TUNABLES", ""))


def keep_freed_memory():
    """Tell glibc's malloc to keep freed memory for reuse instead of returning it to
    the system (every Stepper calls it; process-wide, like numba's thread count).

    Nothing is changed where the environment already sets glibc's malloc
    (GLIBC_MALLOC_ENV or a glibc.malloc tunable): that is also the way to keep
    glibc's own behaviour, e.g. MALLOC_TRIM_THRESHOLD_=131072. Returns the settings
    that took effect, {} where none did (no glibc, e.g. macOS, Windows, musl)."""
    if _user_decides() or platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return {}
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):
        return {}
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    done = {}
    for name, param, values in (("mmap_threshold", M_MMAP_THRESHOLD, (MMAP_THRESHOLD, MMAP_THRESHOLD_FALLBACK)),
                                ("trim_threshold", M_TRIM_THRESHOLD, (TRIM_THRESHOLD,)),
                                ("top_pad", M_TOP_PAD, (TOP_PAD,))):
        for value in values:
            if mallopt(param, value) == 1:
                done[name] = value
                break
    return done
