"""The EKF's covariance algebra compiled with numba (the filter's fast path).

Eq 8's P = F P F^T + Q and eq 9's Joseph-form update; the dense numpy form in
``filter.HullEkf`` is the test oracle and the fallback.

Design notes: ``docs/design/ekf.md``, section ``morvarid_ekf.kernels``.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None
    AVAILABLE = False

TWO_PI = 2.0 * math.pi


def _jit(fn):
    if numba is None:  # pragma: no cover
        return fn
    return numba.njit(cache=True, fastmath=False, nogil=True)(fn)


@_jit
def _mul(A, B):
    """A B (small dense matrices)."""
    m, p = A.shape
    n = B.shape[1]
    out = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            s = 0.0
            for k in range(p):
                s += A[i, k] * B[k, j]
            out[i, j] = s
    return out


@_jit
def _mul_bt(A, B):
    """A B^T (small dense matrices)."""
    m, p = A.shape
    n = B.shape[0]
    out = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            s = 0.0
            for k in range(p):
                s += A[i, k] * B[j, k]
            out[i, j] = s
    return out


@_jit
def _cholesky_lower(P, C):
    """C = lower Cholesky factor of P (upper part zeroed); False if P is not PD."""
    n = P.shape[0]
    for j in range(n):
        s = P[j, j]
        for k in range(j):
            s -= C[j, k] * C[j, k]
        if not s > 0.0:  # also NaN
            return False
        d = math.sqrt(s)
        C[j, j] = d
        for i in range(j + 1, n):
            t = P[i, j]
            for k in range(j):
                t -= C[i, k] * C[j, k]
            C[i, j] = t / d
        for i in range(j):
            C[i, j] = 0.0
    return True


@_jit
def predict_factor(F, C, q):
    """(F C)(F C)^T + diag(q), C lower triangular: exactly symmetric, PSD + q."""
    n = F.shape[0]
    G = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(j, n):  # C[k, j] = 0 for k < j
                s += F[i, k] * C[k, j]
            G[i, j] = s
    P = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = 0.0
            for k in range(n):
                s += G[i, k] * G[j, k]
            P[i, j] = s
            P[j, i] = s
        P[i, i] += q[i]
    return P


@_jit
def predict_plain(F, P, q):
    """F P F^T + diag(q), symmetrised exactly ((A + A^T) / 2 on one triangle)."""
    n = F.shape[0]
    B = _mul_bt(_mul(F, P), F)
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            v = 0.5 * (B[i, j] + B[j, i])
            out[i, j] = v
            out[j, i] = v
        out[i, i] += q[i]
    return out


@_jit
def _inverse_spd(S, m):
    """Inverse of the small symmetric S (upper triangle read), by Gauss-Jordan."""
    A = np.empty((m, 2 * m))
    for i in range(m):
        for j in range(m):
            A[i, j] = S[i, j] if i <= j else S[j, i]
            A[i, m + j] = 1.0 if i == j else 0.0
    for c in range(m):
        p = c
        for r in range(c + 1, m):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for j in range(2 * m):
                A[c, j], A[p, j] = A[p, j], A[c, j]
        d = A[c, c]
        for j in range(2 * m):
            A[c, j] /= d
        for r in range(m):
            if r != c:
                f = A[r, c]
                if f != 0.0:
                    for j in range(2 * m):
                        A[r, j] -= f * A[c, j]
    Si = np.empty((m, m))
    for i in range(m):
        for j in range(i, m):  # symmetric by construction: mirror the upper triangle
            Si[i, j] = A[i, m + j]
            Si[j, i] = A[i, m + j]
    return Si


@_jit
def update(P, x, H, R, nu, gate, consider_b, psi_index):
    """Gated Joseph-form update with H (m x n), R (m x m), innovation nu (m).

    Returns ``(accepted, nis, x+, P+, C, pd)``: nis = nu^T S^-1 nu; when it is not
    within ``gate`` (or NaN) nothing is computed and x, P come back unchanged. Else
    K^T = S^-1 L with L = H P (the bias columns zeroed when ``consider_b`` >= 0: the
    Schmidt consider filter), x+ = x + K nu (heading wrapped), and
    P+ = P + N + N^T with N = K G^T, G = K S / 2 - P H^T, the Joseph form
    (I - K H) P (I - K H)^T + K R K^T written out (see ``filter.HullEkf.update``),
    exactly symmetric; C its lower Cholesky factor, ``pd`` False if P+ is not PD.
    """
    m, n = H.shape
    L = _mul(H, P)
    S = np.empty((m, m))
    for i in range(m):
        for j in range(i, m):
            s = R[i, j]
            for k in range(n):
                s += L[i, k] * H[j, k]
            S[i, j] = s
            S[j, i] = s
    Si = _inverse_spd(S, m)
    nis = 0.0
    for i in range(m):
        for j in range(m):
            nis += nu[i] * Si[i, j] * nu[j]
    if not nis <= gate:
        return False, nis, x, P, P, False
    Kt = _mul(Si, L)
    if consider_b >= 0:
        for i in range(m):
            Kt[i, consider_b] = 0.0
            Kt[i, consider_b + 1] = 0.0
    xn = x.copy()
    for j in range(n):
        s = 0.0
        for k in range(m):
            s += nu[k] * Kt[k, j]
        xn[j] += s
    psi = xn[psi_index]
    if not (-math.pi <= psi < math.pi):
        xn[psi_index] = (psi + math.pi) % TWO_PI - math.pi
    Gt = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            s = 0.0
            for k in range(m):
                s += 0.5 * S[i, k] * Kt[k, j]
            Gt[i, j] = s - L[i, j]
    N = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(m):
                s += Kt[k, i] * Gt[k, j]
            N[i, j] = s
    Pn = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            v = P[i, j] + (N[i, j] + N[j, i])
            Pn[i, j] = v
            Pn[j, i] = v
    C = np.zeros((n, n))
    pd = _cholesky_lower(Pn, C)
    return True, nis, xn, Pn, C, pd


_warm = False


def warm_up(n: int) -> None:
    """Compile (or load from the cache) every kernel now, so the first sensor message
    does not wait for it. Once per process: the machine code depends on the argument
    types, not on the number of states ``n`` of the filter that asks."""
    global _warm
    if not AVAILABLE or _warm:
        return
    _warm = True
    P = np.eye(n)
    F = np.eye(n)
    q = np.zeros(n)
    x = np.zeros(n)
    C = np.eye(n)
    predict_factor(F, C, q)
    predict_plain(F, P, q)
    for m in (1, 2, 3):
        H = np.zeros((m, n))
        for i in range(m):
            H[i, i] = 1.0
        update(P, x, H, np.eye(m), np.zeros(m), 1e12, -1, 2)
