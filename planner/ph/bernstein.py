"""Bernstein-form polynomial helpers on [0, 1] (real or complex coefficients)."""
from __future__ import annotations

from math import comb

import numpy as np


def basis(degree: int, t: np.ndarray) -> np.ndarray:
    """Bernstein basis b_k^n(t) (eq. 3.3.2), shape (len(t), degree + 1)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
    k = np.arange(degree + 1)[None, :]
    binom = np.array([comb(degree, i) for i in range(degree + 1)], dtype=float)[None, :]
    return binom * (1.0 - t) ** (degree - k) * t ** k


def derivative_basis(degree: int, t: np.ndarray) -> np.ndarray:
    """d/dt of the Bernstein basis, shape (len(t), degree + 1)."""
    lower = basis(degree - 1, t)
    out = np.zeros((lower.shape[0], degree + 1))
    out[:, :-1] -= degree * lower
    out[:, 1:] += degree * lower
    return out


def evaluate(coefficients: np.ndarray, t) -> np.ndarray:
    """Value of the polynomial with these Bernstein coefficients at t (vectorised over t)."""
    coefficients = np.asarray(coefficients)
    return basis(len(coefficients) - 1, t) @ coefficients


def product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Bernstein coefficients of the product of two polynomials (eq. 3.3.4)."""
    m, n = len(a) - 1, len(b) - 1
    out = np.zeros(m + n + 1, dtype=np.result_type(a, b))
    for i in range(m + 1):
        for j in range(n + 1):
            out[i + j] += comb(m, i) * comb(n, j) / comb(m + n, i + j) * a[i] * b[j]
    return out


def split(coefficients: np.ndarray, t: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """De Casteljau subdivision at t: coefficients of the pieces on [0, t] and [t, 1], each reparametrised to [0, 1]."""
    work = np.array(coefficients, dtype=np.result_type(coefficients, float))
    left, right = [work[0]], [work[-1]]
    while len(work) > 1:
        work = (1.0 - t) * work[:-1] + t * work[1:]
        left.append(work[0])
        right.append(work[-1])
    return np.array(left), np.array(right[::-1])


def power_coefficients(coefficients) -> list:
    """Power-basis coefficients, highest first (``np.polyval``'s order), of the polynomial with these Bernstein
    coefficients: a_j = C(n, j) sum_i (-1)^(j-i) C(j, i) b_i. Exact up to rounding, in plain Python numbers, each
    sum added up left to right in a loop: not a fit (``np.polyfit`` goes through LAPACK, whose result depends on the
    CPU's BLAS kernel), and not ``sum()``, which Python 3.12 compensates."""
    b = list(coefficients)
    n = len(b) - 1
    low_first = []
    for j in range(n + 1):
        total = 0.0
        for i in range(j + 1):
            total = total + (-1) ** (j - i) * comb(j, i) * b[i]
        low_first.append(comb(n, j) * total)
    return low_first[::-1]
