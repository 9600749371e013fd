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


#: the Gram path's limit on cond(A^T A) = cond(A)^2: one refinement recovers the amplitudes while cond(A)^2 eps
#: is well below 1 (1e12 eps = 2e-4); beyond, the evaluation is the orthonormal basis's
MAX_GRAM_CONDITION = 1e12


def _uniform_step(t):
    """The grid's step ``h`` [s] when ``t`` is uniform (``t_k = t_0 + k h`` within 1e-9 h) and long, else None."""
    N = t.size
    if N <= 256:
        return None
    h = (t[-1] - t[0]) / (N - 1)
    if h > 0 and np.max(np.abs(np.diff(t) - h)) < 1e-9 * h:
        return float(h)
    return None


class _GramModel:
    """The separable model of :class:`_SeparableModel` on a uniform grid, its Levenberg-Marquardt problem compressed.

    Every column of ``[A, D]`` (``A = [1, Re u, Im u]`` with ``u_i = e^{p_i t}``, ``p_i = -sigma_i + i
    omega_i``; ``D`` Kaufman's ``dA/dtheta A^+ y``) is ``Re(kappa t^m e^{p t})`` with ``m`` 0 or 1, so each
    entry of their Gram matrix is ``Re(kappa_a kappa_b F_m(p_a + p_b) + kappa_a conj(kappa_b) F_m(p_a +
    conj(p_b))) / 2`` with the sums ``F_m(q) = sum_k t_k^m e^{q t_k}`` (``m`` 0 to 2), taken over the grid
    as ``sqrt(N) x sqrt(N)`` products of the pole tables of :func:`_pole_powers` (the same terms as the
    columns' own products, summed in blocks). Only the products with the record (``A^T y``, the residual
    ``r = A c - y`` and ``D^T r``) touch the ``N`` samples: ``O(N n)`` per evaluation instead of the
    ``O(N n^2)`` of an orthonormal basis and ``P_perp D``.

    Levenberg-Marquardt (MINPACK) is given the problem in its ``2n + 1`` rows ``f' = [c', s]``, ``J' = [T;
    0]``: ``T`` the Cholesky factor of ``J^T J = D^T D - D^T A (A^T A)^-1 A^T D``, ``c' = T^-T J^T r`` and
    ``s^2 = |r|^2 - |c'|^2``. ``|f' + J' p| = |r + J p|`` for every step ``p`` and ``|f'| = |r|``: MINPACK's
    steps, step control and stopping tests are those of the full ``N``-row problem (they depend on ``J^T J``,
    ``J^T r`` and ``|r|`` only), whose QR of an ``N x 2n`` matrix per step it no longer does. The amplitudes are ``(A^T
    A)^-1 A^T y`` refined once with the residual computed on the samples (the Gram matrix squares the
    condition number; the refinement takes it back), and the gradient ``J^T r`` is computed from that
    residual: the minimum is the full problem's. Where a sum overflows, ``cond(A^T A)`` is above
    :data:`MAX_GRAM_CONDITION` or a Cholesky factor does not exist (columns dependent to rounding), the
    evaluation is :class:`_SeparableModel`'s (its orthonormal basis, a QR of its Jacobian), as before.
    """

    def __init__(self, t, y, h):
        self.t, self.y, self.h = t, y, h
        N = t.size
        self.B = B = int(math.isqrt(N)) + 1
        self.M = M = -(-N // B)
        self.L = N - B * (M - 1)                        # samples in the last block
        self.tau = h * np.arange(B)
        self.T_big = t[0] + h * B * np.arange(M)
        self._key = None
        self._full = _SeparableModel(t, y)

    # the sums F_m(q) for every pair of the poles P (with 0 first: the constant column)
    def _pair_sums(self, small, big):
        tau, Tb, L = self.tau, self.T_big, self.L
        powers = np.stack([np.ones_like(tau), tau, tau * tau])            # 3 x B

        def sums(ps, pb):
            # ps: B x Q, pb: M x Q terms e^{q tau_j}, e^{q T_m}
            s_full = powers @ ps                                          # 3 x Q
            s_last = powers[:, :L] @ ps[:L]
            bm = pb[:-1]
            Tm = Tb[:-1, None]
            big0, big1, big2 = bm.sum(0), (Tm * bm).sum(0), (Tm * Tm * bm).sum(0)
            bl, Tl = pb[-1], Tb[-1]
            F0 = big0 * s_full[0] + bl * s_last[0]
            F1 = big1 * s_full[0] + big0 * s_full[1] + bl * (Tl * s_last[0] + s_last[1])
            F2 = (big2 * s_full[0] + 2 * big1 * s_full[1] + big0 * s_full[2]
                  + bl * (Tl * Tl * s_last[0] + 2 * Tl * s_last[1] + s_last[2]))
            return np.stack([F0, F1, F2])

        k = small.shape[1]
        plain = sums((small[:, :, None] * small[:, None, :]).reshape(self.B, k * k),
                     (big[:, :, None] * big[:, None, :]).reshape(self.M, k * k)).reshape(3, k, k)
        conj = sums((small[:, :, None] * small[:, None, :].conj()).reshape(self.B, k * k),
                    (big[:, :, None] * big[:, None, :].conj()).reshape(self.M, k * k)).reshape(3, k, k)
        return plain, conj

    @staticmethod
    def _gram(Fp, Fc, ka, ma, ia, kb, mb, ib):
        """Gram matrix of the columns ``Re(ka t^ma e^{P[ia] t})`` against ``Re(kb t^mb e^{P[ib] t})``."""
        msum = ma[:, None] + mb[None, :]
        I, J = ia[:, None], ib[None, :]
        return 0.5 * (ka[:, None] * kb[None, :] * Fp[msum, I, J]
                      + ka[:, None] * kb.conj()[None, :] * Fc[msum, I, J]).real

    def _at(self, theta):
        key = theta.tobytes()
        if key == self._key:
            return self._val
        n = theta.size // 2
        s = np.concatenate([[0.0], -theta[:n] + 1j * theta[n:]])
        with np.errstate(over="ignore", invalid="ignore"):
            small = np.exp(np.outer(self.tau, s))
            big = np.exp(np.outer(self.T_big, s))
            val = self._compressed(theta, n, small, big)
        self._key, self._val = key, val
        return val

    def _compressed(self, theta, n, small, big):
        t, y, N = self.t, self.y, self.t.size
        if not (np.isfinite(small).all() and np.isfinite(big).all()):
            return self._from_full(theta, n)          # a trial step that overflowed: the basis's verdict
        W = (big[:, None, 1:] * small[None, :, 1:]).reshape(self.M * self.B, n)[:N]
        Fp, Fc = self._pair_sums(small, big)
        if not (np.isfinite(W).all() and np.isfinite(Fp).all() and np.isfinite(Fc).all()):
            return self._from_full(theta, n)
        from scipy.linalg import cho_factor, cho_solve, solve_triangular
        from scipy.linalg.lapack import dtrcon

        idx = np.arange(1, n + 1)
        kA = np.concatenate([[1.0 + 0j], np.ones(n, complex), np.full(n, -1j)])
        mA = np.zeros(1 + 2 * n, int)
        iA = np.concatenate([[0], idx, idx])
        G_AA = self._gram(Fp, Fc, kA, mA, iA, kA, mA, iA)

        Wr = W.view(float)                            # N x 2n: Re u_1, Im u_1, Re u_2, ... (real products only)

        def project(v):                               # A^T v
            w = np.einsum("ij,i->j", Wr, v)
            return np.concatenate([[v.sum()], w[0::2], w[1::2]])

        def model(coef):                              # A coef
            ab = np.empty(2 * n)
            ab[0::2], ab[1::2] = coef[1:1 + n], coef[1 + n:]
            return coef[0] + np.einsum("ij,j->i", Wr, ab)

        try:
            # beyond cond(A) = 1e6 (a component grown or decayed by many orders over the record) the normal
            # equations, even refined, are not the basis's least squares: that case is the basis's (below)
            chol = cho_factor(G_AA, lower=False, check_finite=False)
            rcond, info = dtrcon(chol[0], norm="1", uplo="U")        # cond(A^T A) = cond(R)^2, estimated
            if info != 0 or not rcond * rcond * MAX_GRAM_CONDITION > 1.0:
                raise np.linalg.LinAlgError("ill-conditioned")
            coef = cho_solve(chol, project(y), check_finite=False)
            r = model(coef) - y
            coef = coef - cho_solve(chol, project(r), check_finite=False)   # one refinement on the samples
            r = model(coef) - y
            g = coef[1:1 + n] - 1j * coef[1 + n:]
            kD = np.concatenate([-g, 1j * g])
            mD = np.ones(2 * n, int)
            iD = np.concatenate([idx, idx])
            G_AD = self._gram(Fp, Fc, kA, mA, iA, kD, mD, iD)
            G_DD = self._gram(Fp, Fc, kD, mD, iD, kD, mD, iD)
            v = np.einsum("ij,i->j", Wr, t * r).view(complex)      # sum_k t_k r_k u_i(t_k)
            Dr = np.concatenate([-(g * v).real, (1j * g * v).real])
            X = cho_solve(chol, G_AD, check_finite=False)
            JTJ = G_DD - G_AD.T @ X
            grad = Dr - X.T @ project(r)
            T = np.linalg.cholesky(0.5 * (JTJ + JTJ.T)).T
            if not np.isfinite(T).all() or np.min(np.abs(np.diag(T))) <= 1e-10 * np.max(np.abs(np.diag(T))):
                raise np.linalg.LinAlgError("ill-conditioned")
            c_ = solve_triangular(T, grad, trans="T", lower=False, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            return self._from_full(theta, n)
        rss = float(r @ r)
        f = np.concatenate([c_, [math.sqrt(max(rss - float(c_ @ c_), 0.0))]])
        Jc = np.vstack([T, np.zeros((1, 2 * n))])
        # the full model's J^T J in (c, sigma, omega, a, b): its columns are those of [A, D]
        order = np.concatenate([[0], 1 + 2 * n + np.arange(2 * n), 1 + np.arange(2 * n)])
        G = np.block([[G_AA, G_AD], [G_AD.T, G_DD]])[np.ix_(order, order)]
        return f, Jc, coef, r, G

    def _from_full(self, theta, n):
        """The compressed problem from :class:`_SeparableModel`'s residual and Jacobian (a QR of ``N x 2n``)."""
        r = self._full.residual(theta)
        coef = self._full._at(theta)[2]
        if not np.isfinite(r).all():
            return np.full(2 * n + 1, np.nan), np.zeros((2 * n + 1, 2 * n)), coef, r, None
        with np.errstate(over="ignore", invalid="ignore"):
            Qj, Rj = _orthonormal_columns(self._full.jacobian(theta))
            c_ = np.einsum("ij,i->j", Qj, r)
        if not (np.isfinite(c_).all() and np.isfinite(Rj).all()):
            # no usable Jacobian (columns overflowed): the residual's norm is kept, a trial judged by it alone
            c_, Rj = np.zeros(2 * n), np.zeros((2 * n, 2 * n))
        rss = float(r @ r)
        f = np.concatenate([c_, [math.sqrt(max(rss - float(c_ @ c_), 0.0))]])
        return f, np.vstack([Rj, np.zeros((1, 2 * n))]), coef, r, None

    def residual(self, theta):
        """The compressed residual ``f'`` (``2n + 1`` rows, ``|f'| = |r|``)."""
        return self._at(theta)[0]

    def jacobian(self, theta):
        """The compressed Jacobian ``J' = [T; 0]``."""
        return self._at(theta)[1]

    def samples_residual(self, theta):
        """The residual on the samples, ``A c - y``."""
        return self._at(theta)[3]

    def parameters(self, theta):
        """The full parameter vector ``(c, sigma, omega, a, b)`` at ``theta``."""
        coef = self._at(theta)[2]
        n = theta.size // 2
        return np.concatenate([[coef[0]], theta[:n], theta[n:], coef[1:1 + n], coef[1 + n:]])

    def full_gram(self, theta):
        """``J^T J`` of the full model (:func:`_jacobian`, parameters ``(c, sigma, omega, a, b)``) at ``theta``
        from the pair sums, or None where the evaluation fell back to the basis."""
        return self._at(theta)[4]


def fit_damped_sinusoids(t, y, sig0, om0, max_nfev: int | None = None):
    """Least-squares refinement from initial poles; ``(params, cov, rss)``.

    The amplitudes are eliminated (:class:`_SeparableModel`): Levenberg-Marquardt
    runs on the ``2 n`` decay rates and frequencies only. ``params`` are
    ``(c, sigma, omega, a, b)`` and ``cov = sigma^2 (J^T J)^-1`` with ``J`` the
    full model's Jacobian (:func:`_jacobian`; on a uniform grid its ``J^T J`` from
    :class:`_GramModel`'s pair sums) at the minimum, ``sigma^2 =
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

    h = _uniform_step(t)
    model = _GramModel(t, y, h) if h is not None else _SeparableModel(t, y)
    res = least_squares(model.residual, np.concatenate([sig0, om0]), jac=model.jacobian, method="lm",
                        x_scale="jac", xtol=1e-10,
                        ftol=STEP_SE_FRACTION**2 / max(t.size, 1), max_nfev=max_nfev or 100 * (1 + 2 * n))
    p = model.parameters(res.x)
    r = model.samples_residual(res.x) if h is not None else model.residual(res.x)
    dof = max(t.size - p.size, 1)
    s2 = float(r @ r) / dof
    JTJ = model.full_gram(res.x) if h is not None else None
    if JTJ is None:
        J = _jacobian(t, p, n)
        JTJ = J.T @ J
    try:
        cov = s2 * np.linalg.inv(JTJ)
    except np.linalg.LinAlgError:
        cov = s2 * np.linalg.pinv(JTJ)
    return p, cov, float(r @ r)
