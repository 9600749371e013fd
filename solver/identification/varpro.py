"""Variable-projection least squares: the poles refined by Levenberg-Marquardt with the amplitudes eliminated."""
from __future__ import annotations

import math

import numpy as np

from .constants import STEP_SE_FRACTION
from .model import _jacobian


def _pole_powers(t, sig, om):
    """``exp((-sig + i om) t)`` as an ``N x n`` complex array.

    On a uniform grid ``t_k = t_0 + k h`` (every fit of :func:`identify`) the
    exponentials are products of two short tables, ``e^{s h B m} e^{s h j}``
    with ``k = B m + j`` and ``B ~ sqrt(N)``: ``2 sqrt(N) n`` transcendentals
    instead of ``3 N n``, each entry within a few ulp of the direct one.
    """
    s = -np.asarray(sig, float) + 1j * np.asarray(om, float)
    N = t.size
    if N > 256:
        h = (t[-1] - t[0]) / (N - 1)
        if h > 0 and np.max(np.abs(np.diff(t) - h)) < 1e-9 * h:
            B = int(math.isqrt(N)) + 1
            M = -(-N // B)
            small = np.exp(np.outer(h * np.arange(B), s))
            big = np.exp(np.outer(t[0] + h * B * np.arange(M), s))
            return (big[:, None, :] * small[None, :, :]).reshape(M * B, s.size)[:N]
    return np.exp(np.outer(t, s))


def _orthonormal_columns(A):
    """``(Q, R)``, ``A = Q R``: classical Gram-Schmidt applied twice ("twice is enough", Giraud et al. 2005).

    In numpy's own loops (einsum), not LAPACK: with the machine's other work, OpenBLAS's threads made one
    Householder QR of a 16 000 x 13 matrix take 1.4 s instead of 1.4 ms. The columns are worked on as
    contiguous rows of ``A^T`` (a quarter faster than strided columns: memory, not arithmetic, is the cost);
    ``Q`` is returned as the transpose's view. A column in the span of the ones before it gets a zero (its
    ``R`` diagonal too: the solve then falls back to ``lstsq``).
    """
    N, m = A.shape
    At = np.ascontiguousarray(A.T)
    Qt = np.empty_like(At)
    R = np.zeros((m, m))
    for j in range(m):
        v = At[j].copy()
        for _ in range(2):
            if j:
                r = np.einsum("ji,i->j", Qt[:j], v)
                v -= np.einsum("ji,j->i", Qt[:j], r)
                R[:j, j] += r
        norm = math.sqrt(float(np.einsum("i,i->", v, v)))
        R[j, j] = norm
        Qt[j] = v / norm if norm > 1e-13 * max(math.sqrt(float(np.einsum("i,i->", At[j], At[j]))), 1e-300) else 0.0
    return Qt.T, R


def _upper_solve(R, b):
    """``R^-1 b`` for an upper-triangular ``R``; LinAlgError when a diagonal is zero (or not finite)."""
    d = np.abs(np.diag(R))
    if not (np.isfinite(R).all() and np.isfinite(b).all()) or d.min() <= 1e-13 * d.max():
        raise np.linalg.LinAlgError("rank-deficient")
    from scipy.linalg import solve_triangular

    return solve_triangular(R, b, lower=False, check_finite=False)


class _SeparableModel:
    """The record's model with the amplitudes eliminated (variable projection, Golub and Pereyra 1973).

    For poles ``theta = (sigma, omega)`` the amplitudes ``(c, a, b)`` are the
    linear least-squares solution ``A(theta)^+ y``; the residual
    ``r(theta) = A A^+ y - y`` has Kaufman's (1975) Jacobian
    ``P_perp dA/dtheta A^+ y`` (``P_perp`` the projector off the columns of
    ``A``). The minimiser is that of the full problem in ``(c, sigma, omega, a,
    b)``, with ``2 n`` nonlinear unknowns instead of ``1 + 4 n``: fewer and
    cheaper Levenberg-Marquardt steps. Evaluations at one ``theta`` are shared
    between the residual and the Jacobian.
    """

    def __init__(self, t, y):
        self.t, self.y = t, y
        self._key = None

    def _at(self, theta):
        key = theta.tobytes()
        if key != self._key:
            n = theta.size // 2
            W = _pole_powers(self.t, theta[:n], theta[n:])
            A = np.hstack([np.ones((self.t.size, 1)), W.real, W.imag])
            Q, R = _orthonormal_columns(A)
            if not np.isfinite(A).all():
                # a trial step that overflowed (a pole grown far negative): a residual the step control rejects
                coef = np.full(A.shape[1], np.nan)
            else:
                try:
                    coef = _upper_solve(R, np.einsum("ij,i->j", Q, self.y))
                except np.linalg.LinAlgError:
                    coef = np.linalg.lstsq(A, self.y, rcond=None)[0]
            self._key, self._val = key, (W, Q, coef, np.einsum("ij,j->i", A, coef) - self.y)
        return self._val

    def residual(self, theta):
        return self._at(theta)[3]

    def jacobian(self, theta):
        W, Q, coef, _ = self._at(theta)
        n = theta.size // 2
        g = W * (coef[1:1 + n] - 1j * coef[1 + n:])
        tt = self.t[:, None]
        D = np.hstack([-tt * g.real, -tt * g.imag])
        return D - np.einsum("ij,jk->ik", Q, np.einsum("ij,ik->jk", Q, D))

    def parameters(self, theta):
        """The full parameter vector ``(c, sigma, omega, a, b)`` at ``theta``."""
        coef = self._at(theta)[2]
        n = theta.size // 2
        return np.concatenate([[coef[0]], theta[:n], theta[n:], coef[1:1 + n], coef[1 + n:]])


def fit_damped_sinusoids(t, y, sig0, om0, max_nfev: int | None = None):
    """Least-squares refinement from initial poles; ``(params, cov, rss)``.

    The amplitudes are eliminated (:class:`_SeparableModel`): Levenberg-Marquardt
    runs on the ``2 n`` decay rates and frequencies only. ``params`` are
    ``(c, sigma, omega, a, b)`` and ``cov = sigma^2 (J^T J)^-1`` with ``J`` the
    full model's Jacobian (:func:`_jacobian`) at the minimum, ``sigma^2 =
    RSS/(N - P)``. ``max_nfev`` bounds the evaluations (default ``100 (1 + 2 n)``):
    a badly conditioned fit (components split by a drifting frequency) otherwise
    iterates for minutes.

    Stopping: near the minimum a Gauss-Newton step of ``k`` standard errors
    lowers the cost ``RSS/2 ~ N sigma^2/2`` by about ``k^2 sigma^2/2``, a
    relative reduction of ``k^2/N``; ``ftol = STEP_SE_FRACTION^2 / N`` stops
    when the step left is below :data:`STEP_SE_FRACTION` of a standard error
    (``xtol = 1e-10``, relative, stops only a fit whose standard errors are
    below that). ``ftol = 1e-12`` spent 13 % of the real record's evaluations
    creeping within 1e-3 of a standard error; 1e-2 would save 30 %, but it
    moved the calibration golden's damping ratios by 1.7e-5 (relative, under
    1 % of their standard errors) beyond the golden's 1e-5 tolerance.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    sig0 = np.maximum(np.asarray(sig0, float), 0.0)
    om0 = np.asarray(om0, float)
    n = sig0.size
    from scipy.optimize import least_squares

    model = _SeparableModel(t, y)
    res = least_squares(model.residual, np.concatenate([sig0, om0]), jac=model.jacobian, method="lm",
                        x_scale="jac", xtol=1e-10,
                        ftol=STEP_SE_FRACTION**2 / max(t.size, 1), max_nfev=max_nfev or 100 * (1 + 2 * n))
    p = model.parameters(res.x)
    r = model.residual(res.x)
    dof = max(t.size - p.size, 1)
    s2 = float(r @ r) / dof
    J = _jacobian(t, p, n)
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = s2 * np.linalg.pinv(J.T @ J)
    return p, cov, float(r @ r)
