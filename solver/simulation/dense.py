"""Dense output: the state at any time from the step records (the exact propagator over the sub-step).

Between records the remainder is the step's polynomial (ETD2RK: linear, its slope over the step;
the forcing's Taylor polynomial exact), so the state at an offset s into a step is the step's own
formula with s for tau (:mod:`.phi`, :mod:`.propagators`)::

    eta(s) = phi_0(s lam) eta + sum_j C_j s^(j+1) phi_(j+1)(s lam)         (eigenbasis records)
    z(s)   = Za(s) X + B1(s) slope                                        (real-coordinate records)

Outputs at any rate share a few offsets into the regular steps: one matrix product per regime for
all of them; queries in steps cut by a switch are evaluated one by one (vectorised).
"""
from __future__ import annotations

import numpy as np

from .phi import phis
from .products import mm


def dense_eigen(model, steps, t_query):
    """States z (len(t), 2n) at ``t_query`` from the step records (exact propagator over the sub-step).

    ``eta(s) = phi_0(s lam) eta + sum_j C_j s^(j+1) phi_(j+1)(s lam)``. Queries in
    regular steps share a few offsets into their step: one matrix product per
    regime; the others (in steps cut by a switch) are evaluated one by one.
    """
    rt, rtau, keys, regs, ETA, RC = steps
    n = model.n
    idx = np.clip(np.searchsorted(rt, t_query, side="right") - 1, 0, len(rt) - 1)
    tau = rtau[idx]
    s = np.minimum(t_query - rt[idx], tau)
    out = np.empty((t_query.size, 2 * n))
    kq = keys[idx]
    h_reg = np.max(rtau) if rtau.size else 0.0
    # records that start on the step grid share the offsets of the queries into them
    on_grid = np.abs(rt / h_reg - np.round(rt / h_reg)) < 1e-7 if h_reg > 0 else np.ones(rt.size, bool)
    grid_q = on_grid[idx]
    for key, reg in regs.items():
        sel = kq == key
        if not np.any(sel):
            continue
        VT = reg.V.T
        jr = np.flatnonzero(sel & grid_q)
        if jr.size:
            s_u, inv = np.unique(np.round(s[jr] * 1e12) / 1e12, return_inverse=True)
            ph = phis(reg.lam[None, :] * s_u[:, None])                       # (5, m, 2n)
            su = s_u[:, None]
            m = len(s_u)
            rec_u, rec_inv = np.unique(idx[jr], return_inverse=True)
            # eta, C0, C1 for every record; C2, C3 (the forcing's higher terms) only where they are not 0
            Mu = np.concatenate([(su ** j * ph[j])[:, :, None] * VT[None] for j in range(3)], axis=1)  # (m, 6n, 2n)
            X = np.concatenate([ETA[rec_u], RC[rec_u, 0], RC[rec_u, 1]], axis=1)
            full = (X @ Mu.transpose(1, 0, 2).reshape(6 * n, m * 2 * n)).reshape(len(rec_u), m, 2 * n)
            hi = np.flatnonzero(np.any(RC[rec_u, 2:] != 0, axis=(1, 2)))
            if hi.size:
                Mh = np.concatenate([(su ** j * ph[j])[:, :, None] * VT[None] for j in (3, 4)], axis=1)
                Xh = RC[rec_u[hi], 2:].reshape(hi.size, 4 * n)
                full[hi] += (Xh @ Mh.transpose(1, 0, 2).reshape(4 * n, m * 2 * n)).reshape(hi.size, m, 2 * n)
            out[jr] = full[rec_inv, inv].real
        jo = np.flatnonzero(sel & ~grid_q)
        if jo.size:
            so = s[jo][:, None]
            ph = phis(reg.lam[None, :] * so)
            ii = idx[jo]
            e = ph[0] * ETA[ii]
            for j in range(4):
                e = e + RC[ii, j] * (so ** (j + 1) * ph[j + 1])
            out[jo] = (e @ VT).real
    return out


def dense_real(model, rec, t_query, fs=None):
    """States z (len(t), 2n) at ``t_query`` from the records of :func:`.fast.integrate_fast`.

    In a step from X with remainder slope s, ``z(t + s) = Za(s) X + B1(s) slope``
    (exact propagators over the sub-step). Queries at the same offset into
    records that start on the step grid share ``[Za(s) | B1(s)]``: one matrix
    product per regime for all of them. With ``fs`` given the queries are
    ``k / fs``; if ``h fs`` is an integer p, query k is sample ``k mod p`` of grid
    step ``k div p`` and the product is written in order. The rest (queries in
    the parts of steps cut by a switch) are evaluated one by one (vectorised) in
    the eigenbasis.
    """
    n = model.n
    n2 = 2 * n
    Rt, Rtau, keys, RX, RS, h = rec["t"], rec["tau"], rec["key"], rec["X"], rec["slope"], rec["h"]
    regs = rec["regimes"]
    nq = t_query.size
    out = np.empty((nq, n2))
    if nq == 0:
        return out
    rows = np.concatenate([RX[:, :3 * n], RS], axis=1)          # [z, F, slope]
    forced = np.flatnonzero(np.any(RX[:, 3 * n + 3:] != 0.0, axis=1))   # records with the hub's forcing
    rel = Rt / h
    gpos = np.rint(rel)
    on_grid = np.abs(rel - gpos) < 1e-7
    done = None
    kinks = rec.get("kinks") or {}
    kq_list, ks_list, ki_list = [], [], []           # queries in steps taken through a switch: index, offset, record
    if kinks:
        kink_r = np.zeros(len(Rt))
        is_kink = np.zeros(len(Rt), bool)
        kink_j = np.zeros(len(Rt), int)
        kink_r[kinks["index"]] = kinks["root"]
        is_kink[kinks["index"]] = True
        kink_j[kinks["index"]] = np.arange(kinks["index"].size)
    p = None if fs is None else h * fs
    if p is not None and abs(p - round(p)) < 1e-9 * max(1.0, p) and round(p) >= 1:
        p = int(round(p))
        gidx = np.flatnonzero(on_grid)                          # records starting on the grid, in order
        Jf = min(nq // p, gidx.size)                           # grid steps whose p samples are all queries
        if Jf and gpos[gidx[Jf - 1]] == Jf - 1:               # then grid step j is record gidx[j]
            offs = np.arange(p) / fs
            gi = gidx[:Jf]
            kj = keys[gi]
            o3 = out[:Jf * p].reshape(Jf, p * n2)
            fj = np.flatnonzero(np.isin(gi, forced)) if forced.size else forced
            if kj[0] == kj[-1] and np.all(kj == kj[0]):
                K, Kd = regs[int(kj[0])].real.dense_kernel(offs)
                mm(rows[gi], K, out=o3)
                if fj.size:
                    o3[fj] += RX[gi[fj], 3 * n + 3:] @ Kd
            else:
                for key in np.unique(kj):
                    sel = np.flatnonzero(kj == key)
                    K, Kd = regs[int(key)].real.dense_kernel(offs)
                    o3[sel] = mm(rows[gi[sel]], K)
                    fs_ = np.intersect1d(sel, fj)
                    if fs_.size:
                        o3[fs_] += RX[gi[fs_], 3 * n + 3:] @ Kd
            done = np.zeros(nq, bool)
            done[:Jf * p] = True
            if kinks:
                jk = np.flatnonzero(is_kink[gi])
                if jk.size:
                    # (samples beyond a record's span, if it is shorter than h, are the next record's)
                    inn = offs[None, :] <= Rtau[gi[jk]][:, None] + 1e-12
                    kq_list.append((jk[:, None] * p + np.arange(p)[None, :])[inn])
                    ks_list.append(np.broadcast_to(offs, inn.shape)[inn])
                    ki_list.append(np.broadcast_to(gi[jk][:, None], inn.shape)[inn])
            # samples beyond the span of their grid step's record (steps cut by a switch)
            short = np.flatnonzero(Rtau[gi] < h * (1 - 1e-9))
            if short.size:
                late = offs[None, :] > Rtau[gi[short]][:, None] + 1e-12
                done[(short[:, None] * p + np.arange(p)[None, :])[late]] = False
    rest = np.arange(nq) if done is None else np.flatnonzero(~done)
    if rest.size:
        hm = rec.get("h_move", h)
        if hm != h:                 # the records on the motion's finer grid share their offsets too
            relm = Rt / hm
            on_grid = on_grid | (np.abs(relm - np.rint(relm)) < 1e-7)
        _dense_rest(model, rec, rows, on_grid, t_query, rest, out)
        if kinks:
            idx = np.clip(np.searchsorted(Rt, t_query[rest], side="right") - 1, 0, len(Rt) - 1)
            sk = np.flatnonzero(is_kink[idx])
            if sk.size:
                kq_list.append(rest[sk])
                ks_list.append(np.minimum(t_query[rest[sk]] - Rt[idx[sk]], Rtau[idx[sk]]))
                ki_list.append(idx[sk])
    if kq_list:
        q = np.concatenate(kq_list)
        s = np.concatenate(ks_list)
        ii = np.concatenate(ki_list)
        r = kink_r[ii]
        late = np.flatnonzero(s > r)
        if late.size:
            _dense_kinks(model, rec, q[late], ii[late], kink_j[ii[late]], s[late], r[late], out)
    return out


def _dense_rest(model, rec, rows, on_grid, t_query, rest, out):
    """The queries ``rest`` one regime at a time: shared offsets by one product, the others one by one."""
    n = model.n
    n2 = 2 * n
    Rt, Rtau, keys, RX, RS, regs = rec["t"], rec["tau"], rec["key"], rec["X"], rec["slope"], rec["regimes"]
    tq = t_query[rest]
    idx = np.clip(np.searchsorted(Rt, tq, side="right") - 1, 0, len(Rt) - 1)
    s = np.minimum(tq - Rt[idx], Rtau[idx])
    kq = keys[idx]
    gq = on_grid[idx]
    for key in np.unique(kq):
        reg = regs[int(key)]
        sel = kq == key
        jr = np.flatnonzero(sel & gq)
        one_by_one = np.flatnonzero(sel & ~gq)
        if jr.size:
            s_u, inv = np.unique(np.round(s[jr] * 1e12) / 1e12, return_inverse=True)
            rec_u, rec_inv = np.unique(idx[jr], return_inverse=True)
            # a kernel for offsets shared by many queries (the frames); a few queries one by one
            if s_u.size * rec_u.size <= 4 * jr.size + 64 and jr.size >= 4 * s_u.size:
                K, Kd = reg.real.dense_kernel(s_u)
                full = mm(rows[rec_u], K) + RX[rec_u, 3 * n + 3:] @ Kd
                full = full.reshape(rec_u.size, s_u.size, n2)
                out[rest[jr]] = full[rec_inv, inv]
            else:
                one_by_one = np.concatenate([one_by_one, jr])
        if one_by_one.size:
            ii = idx[one_by_one]
            X = RX[ii]
            dd = X[:, 3 * n + 3:]
            forcing = bool(np.any(dd))
            Q = reg.real.step_consts(s[one_by_one], forcing=forcing, stacked=True)    # (5, nq, 2n)
            e = Q[0] * (X[:, :n2] @ reg.Vinv.T) + Q[1] * (X[:, n2:3 * n] @ reg.Wn.T) + Q[2] * (RS[ii] @ reg.Wn.T)
            if forcing:
                e += (dd[:, 0:1] * Q[1] + dd[:, 1:2] * Q[2] + dd[:, 2:3] * Q[3] + dd[:, 3:4] * Q[4]) * reg.wb
            out[rest[one_by_one]] = (e @ reg.V.T).real


def _dense_kinks(model, rec, q, ii, jj, s, r, out):
    """Add ``B1(s - r) (s2 - s1)`` to queries q at s into the steps ii (the jj-th taken through a swap, at r).

    ``B1(tau) w = Re V Q1(tau) W_n w`` with ``Q1(tau) = (exp(lam tau) - 1 - lam tau)/lam^2``: per swap
    the vectors ``u = W_n w / lam^2``, ``Re V u`` and ``Re V lam u``; ``exp(lam (s - r))`` as
    ``exp(lam s) exp(-lam r)`` (the queries share a few offsets s). The cancellation in Q1 for small
    lam tau costs eps/|lam|^2 in absolute terms: nothing.
    """
    jump = rec["kinks"]["jump"]
    keys = rec["key"][ii]
    uk = np.unique(keys)
    tau = s - r
    for key in uk:
        reg = rec["regimes"][int(key)]
        sel = slice(None) if uk.size == 1 else np.flatnonzero(keys == key)
        lam = reg.lam
        u = (jump @ reg.Wn.T) / (lam * lam)                        # per swap
        c0 = (u @ reg.V.T).real
        c1 = ((u * lam) @ reg.V.T).real
        j, ts = jj[sel], tau[sel]
        if float(np.max(-lam.real)) * float(np.max(r[sel])) < 300.0:
            s_u, s_inv = np.unique(s[sel], return_inverse=True)
            jr = np.unique(j)
            w = np.zeros_like(u)
            w[jr] = np.exp(-np.asarray(rec["kinks"]["root"])[jr][:, None] * lam) * u[jr]
            e = np.exp(s_u[:, None] * lam)[s_inv]
            e *= w[j]
        else:
            e = np.exp(ts[:, None] * lam)
            e *= u[j]
        VT = reg.real.VT_split
        corr = mm(np.ascontiguousarray(e).view(float), VT)       # Re(e V^T) in real arithmetic
        corr -= c0[j]
        corr -= ts[:, None] * c1[j]
        out[q[sel]] += corr
