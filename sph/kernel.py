"""Smoothing kernels W(r) and dW/dr with compact support h (docs/method.md section 2).

Kernels are identified by an integer code so that numba kernels can take them
as a plain argument:

- ``QUADRATIC`` (the paper's eq. 8): W(q) = 6/(pi h^2) (1 - q)^2, q = r/h < 1.
- ``WENDLAND`` (Wendland C2, 2-D): W(q) = 7/(pi h^2) (1 - q)^4 (1 + 4 q).

Both integrate to 1 over the plane.
"""
import math

import numpy as np
from numba import njit, prange

QUADRATIC = 0
WENDLAND = 1

KERNELS = {"quadratic": QUADRATIC, "wendland": WENDLAND}


def kernel_code(name):
    """Integer code of a kernel name; ValueError naming the allowed values."""
    try:
        return KERNELS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"kernel: {name!r} is not one of {', '.join(map(repr, KERNELS))}"
        ) from None


@njit(cache=True, inline="always")
def kernel_value(r, h, kernel):
    """W(r) for support radius h."""
    q = r / h
    if q >= 1.0:
        return 0.0
    if kernel == WENDLAND:
        return 7.0 / (math.pi * h * h) * (1.0 - q) ** 4 * (1.0 + 4.0 * q)
    return 6.0 / (math.pi * h * h) * (1.0 - q) ** 2


@njit(cache=True, inline="always")
def kernel_derivative(r, h, kernel):
    """dW/dr at r for support radius h (grad_i W_ij = dW/dr(r_ij) e_ij)."""
    q = r / h
    if q >= 1.0:
        return 0.0
    if kernel == WENDLAND:
        return -140.0 / (math.pi * h**3) * q * (1.0 - q) ** 3
    return -12.0 / (math.pi * h**3) * (1.0 - q)


@njit(cache=True, parallel=True)
def _kernel_arrays(r, h, kernel):
    w = np.empty_like(r)
    dw = np.empty_like(r)
    for k in prange(r.shape[0]):
        w[k] = kernel_value(r[k], h, kernel)
        dw[k] = kernel_derivative(r[k], h, kernel)
    return w, dw


def W(r, h, kernel="quadratic"):
    """Kernel values at distances r (array or scalar)."""
    r = np.atleast_1d(np.asarray(r, dtype=np.float64))
    return _kernel_arrays(r.ravel(), float(h), kernel_code(kernel))[0].reshape(r.shape)


def dW(r, h, kernel="quadratic"):
    """dW/dr at distances r (array or scalar)."""
    r = np.atleast_1d(np.asarray(r, dtype=np.float64))
    return _kernel_arrays(r.ravel(), float(h), kernel_code(kernel))[1].reshape(r.shape)
