"""Tucker-Wang bit-rock law, mean and random (nonparametric), and its implicit solution.

Law (docs/theory.md §7), with Z(w) = w / sqrt(w^2 + e^2):
    WOB = (rop - a3 w Z) / (a2 Z^2) + a1 / a2        (N, compressive positive)
    TOB = a4 w / (w^2 + e^2) rop + a5 Z               (N m, resisting torque)
equivalently the forward form rop = Z^2 (a2 WOB - a1) + a3 w Z, finite at w = 0.

Random law (docs/theory.md §8): F = -L^T G L xdot with A = L^T L = diag(A11, A22),
A11 = WOB / rop, A22 = TOB / w, so
    WOB_r = G11 WOB + G12 sqrt(WOB TOB w / rop) s_w
    TOB_r = G22 TOB + G12 sqrt(WOB TOB rop / w) s_w
exactly as the paper writes it inside its admissible set rop > 0, WOB > 0, TOB > 0; outside it
the cross terms vanish. In rop there is no cut-off: the singularity of WOB_r at rop -> 0+ is
what stalls the bit (below). In w the cross terms carry the smooth cut-off
s_w = w^2 / (w^2 + W_EPS^2) (0 for w <= 0), so that the torque stays finite when the bit sticks.

Contact of the bit with the rock is unilateral, in three modes (``OFF_BOTTOM``, ``DRILLING``,
``STALLED``): the rock pushes (WOB >= 0), is never drilled backwards (rop >= 0) and never pulls.
Within a Newmark step the bit velocities x = (rop, w) satisfy x = x0 + W F(x), F = (WOB0 - WOB,
-TOB), with W the constant 2x2 compliance of the reduced model (see integrator.py).
- Drilling: the law with rop > 0, solved by Newton on (w, WOB_m) with rop eliminated by the
  forward law (``solve_on_bottom``). With G12 > 0 the step equation has two roots, the stable
  one (larger rop) is taken; when none exists the bit stalls.
- Stalled: rop = 0 held; F_u is the reaction the string supplies (axial row) and the torque is
  the law's at rop = 0, G22 a5 Z(w) (the cross term vanishes), a scalar Newton in w
  (``solve_stalled``). With G12 > 0 the law needs an unbounded WOB to start drilling from
  rop = 0+, so a stalled bit stays stalled (as in continuous time, whatever dt); with G12 <= 0
  it drills again as soon as the law has a root with rop > 0.
- Off bottom: lift-off when the rock would have to pull (WOB <= 0); landing when the bit's
  displacement reaches the hole bottom again (integrator.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring_ros.config import BitRock

W_EPS = 0.05  # rad/s, cut-off speed of the random cross terms in w

# Contact modes of the bit (values of the integrator's state slot).
OFF_BOTTOM = 0.0
DRILLING = 1.0
STALLED = 2.0

ROP_MAX = 0.05  # m/s, top of the scan for the drilling root (far above any rate of penetration)
SCAN_RATIO = 1.25  # ratio of consecutive rop of the scan
ROOT_RTOL = 1e-13  # relative precision of the initial rop of a random law
SCAN_POINTS = 70  # down to ROP_MAX / 1.25^69 = 1e-8 m/s


class LawParams(NamedTuple):
    """Constants of the mean law (SI)."""

    a1: float  # m/s
    a2: float  # m/(N s)
    a3: float  # m/rad
    a4: float  # N rad
    a5: float  # N m
    e: float  # rad/s, regularization of Z(w)


class GermEntries(NamedTuple):
    """The entries of the symmetric 2x2 random germ G (identity = mean law)."""

    g11: float
    g12: float
    g22: float


@dataclass(frozen=True)
class BitLaw:
    """Parameters of the law as named tuples of floats for the compiled kernels."""

    params: LawParams
    germ: GermEntries

    @classmethod
    def from_config(cls, bit_rock: BitRock, germ: np.ndarray | None = None) -> BitLaw:
        """Law of the configuration; ``germ`` is the 2x2 random germ (identity = mean law)."""
        g = np.eye(2) if germ is None else np.asarray(germ, dtype=float)
        p = LawParams(
            float(bit_rock.a1),
            float(bit_rock.a2),
            float(bit_rock.a3),
            float(bit_rock.a4),
            float(bit_rock.a5),
            float(bit_rock.regularization),
        )
        return cls(params=p, germ=GermEntries(float(g[0, 0]), float(g[0, 1]), float(g[1, 1])))


@njit(cache=True)
def _z(w, e):
    return w / math.sqrt(w * w + e * e)


@njit(cache=True)
def forward_rop(wob_m, w, p):
    """Mean-law rate of penetration (m/s) at mean WOB ``wob_m`` (N) and bit speed ``w`` (rad/s)."""
    z = _z(w, p.e)
    return z * z * (p.a2 * wob_m - p.a1) + p.a3 * w * z


@njit(cache=True)
def mean_tob(rop, w, p):
    """Mean-law torque on bit (N m)."""
    return p.a4 * w / (w * w + p.e * p.e) * rop + p.a5 * _z(w, p.e)


@njit(cache=True)
def _wob_of(rop, w, p):
    z = _z(w, p.e)
    return (rop - p.a3 * w * z) / (p.a2 * z * z) + p.a1 / p.a2


@njit(cache=True)
def random_forces(wob_m, rop, w, p, g):
    """Random-law (WOB_r, TOB_r) from the mean WOB, rop and w; ``g`` the GermEntries."""
    tob_m = mean_tob(rop, w, p)
    wob_r = g.g11 * wob_m
    tob_r = g.g22 * tob_m
    if g.g12 != 0.0 and wob_m > 0.0 and tob_m > 0.0 and rop > 0.0 and w > 0.0:
        chi = w * w / (w * w + W_EPS * W_EPS)
        prod = wob_m * tob_m
        wob_r += g.g12 * math.sqrt(prod * w / rop) * chi
        tob_r += g.g12 * math.sqrt(prod * rop / w) * chi
    return wob_r, tob_r


@njit(cache=True)
def _residual(w, wob_m, x0u, x0w, wmat, wob0, p, g):
    rop = forward_rop(wob_m, w, p)
    wob_r, tob_r = random_forces(wob_m, rop, w, p, g)
    fu = wob0 - wob_r
    ft = -tob_r
    r1 = rop - x0u - wmat[0, 0] * fu - wmat[0, 1] * ft
    r2 = w - x0w - wmat[1, 0] * fu - wmat[1, 1] * ft
    return r1, r2, rop, wob_r, tob_r


@njit(cache=True)
def solve_on_bottom(x0u, x0w, wmat, wob0, p, g, w_guess, wob_guess, tol, max_iter):
    """Newton on (w, WOB_m) for x = x0 + W F(x) with the bit drilling.

    Returns (ok, rop, w, wob_r, tob_r, wob_m, iterations, det): ``det`` is the determinant of the
    last Jacobian in (w, WOB_m), negative on the stable root (-1 when no Newton step was taken).
    Residuals are scaled so that the tolerance is relative: rop by 1e-3 m/s, w by 1 rad/s.
    """
    w = w_guess
    wm = wob_guess
    sw = 1.0e5  # N, scale of WOB in the finite-difference steps
    det = -1.0
    for it in range(max_iter):
        r1, r2, rop, wob_r, tob_r = _residual(w, wm, x0u, x0w, wmat, wob0, p, g)
        n1 = r1 / 1.0e-3
        n2 = r2
        if math.sqrt(n1 * n1 + n2 * n2) < tol:
            return True, rop, w, wob_r, tob_r, wm, it, det
        hw = 1.0e-7 * (1.0 + abs(w))
        hb = 1.0e-7 * (sw + abs(wm))
        a1, a2, _, _, _ = _residual(w + hw, wm, x0u, x0w, wmat, wob0, p, g)
        b1, b2, _, _, _ = _residual(w, wm + hb, x0u, x0w, wmat, wob0, p, g)
        j11 = (a1 - r1) / hw
        j21 = (a2 - r2) / hw
        j12 = (b1 - r1) / hb
        j22 = (b2 - r2) / hb
        det = j11 * j22 - j12 * j21
        if det == 0.0 or not math.isfinite(det):
            return False, rop, w, wob_r, tob_r, wm, it, det
        dw = (j22 * r1 - j12 * r2) / det
        db = (-j21 * r1 + j11 * r2) / det
        # Damped step: limit the change of w to 2 rad/s and of WOB to its scale per iteration.
        lim = max(abs(dw) / 2.0, abs(db) / (sw + abs(wm)), 1.0)
        w -= dw / lim
        wm -= db / lim
    r1, r2, rop, wob_r, tob_r = _residual(w, wm, x0u, x0w, wmat, wob0, p, g)
    ok = math.sqrt((r1 / 1.0e-3) ** 2 + r2 * r2) < tol
    return ok, rop, w, wob_r, tob_r, wm, max_iter, det


@njit(cache=True)
def solve_stalled(x0u, x0w, wmat, p, g, w_guess, tol, max_iter):
    """The bit held on the rock at rop = 0: returns (ok, w, F_u, F_theta) in rad/s, N, N m.

    The axial row 0 = x0u + W00 F_u + W01 F_theta gives F_u; the torsional row is then the
    scalar equation w = c + s F_theta(w), F_theta = -G22 a5 Z(w), s the Schur complement of W00,
    increasing in w with its root bracketed by |Z| < 1 (safeguarded Newton).
    """
    c = x0w - wmat[1, 0] * x0u / wmat[0, 0]
    s = wmat[1, 1] - wmat[1, 0] * wmat[0, 1] / wmat[0, 0]
    k = g.g22 * p.a5
    lo = c - abs(s * k)
    hi = c + abs(s * k)
    w = min(max(w_guess, lo), hi)
    ok = False
    for _ in range(max_iter):
        r = w - c + s * k * _z(w, p.e)
        if r > 0.0:
            hi = w
        else:
            lo = w
        d = 1.0 + s * k * p.e * p.e / (w * w + p.e * p.e) ** 1.5
        w_new = w - r / d
        if not (lo <= w_new <= hi):
            w_new = 0.5 * (lo + hi)
        done = abs(w_new - w) <= tol * (1.0 + abs(w))
        w = w_new
        if done:
            ok = True
            break
    ft = -k * _z(w, p.e)
    fu = -(x0u + wmat[0, 1] * ft) / wmat[0, 0]
    return ok, w, fu, ft


@njit(cache=True)
def _scan_guess(x0u, x0w, wmat, wob0, p, g, w):
    """WOB_m just above the largest drilling root of the axial row at fixed w, or NaN if the
    axial residual is positive at every rop of the scan (no drilling solution)."""
    rop_above = ROP_MAX
    rop = ROP_MAX
    for _ in range(SCAN_POINTS):
        wm = _wob_of(rop, w, p)
        r1, _, _, _, _ = _residual(w, wm, x0u, x0w, wmat, wob0, p, g)
        if r1 < 0.0:
            return _wob_of(rop_above, w, p)
        rop_above = rop
        rop /= SCAN_RATIO
    return math.nan


@njit(cache=True)
def _drilling(x0u, x0w, wmat, wob0, p, g, w_guess, wob_guess, tol, max_iter):
    """The stable drilling solution: (status, w, WOB, TOB, WOB_m), status 1 when found, 0 when
    there is none with rop > 0, -1 when Newton failed on a law with a single root (G12 <= 0)."""
    ok, rop, w, wob_r, tob_r, wm, _, det = solve_on_bottom(
        x0u, x0w, wmat, wob0, p, g, w_guess, wob_guess, tol, max_iter
    )
    if g.g12 <= 0.0:
        status = (1 if rop > 0.0 else 0) if ok else -1
        return status, w, wob_r, tob_r, wm
    if ok and rop > 0.0 and det < 0.0:
        return 1, w, wob_r, tob_r, wm
    # Two roots or none: start again from just above the largest root of the scan.
    guess = _scan_guess(x0u, x0w, wmat, wob0, p, g, w_guess)
    if not math.isfinite(guess):
        return 0, w, wob_r, tob_r, wm
    ok, rop, w, wob_r, tob_r, wm, _, det = solve_on_bottom(
        x0u, x0w, wmat, wob0, p, g, w_guess, guess, tol, max_iter
    )
    return (1 if ok and rop > 0.0 and det < 0.0 else 0), w, wob_r, tob_r, wm


@njit(cache=True)
def bit_on_rock(x0u, x0w, wmat, wob0, p, g, mode, w_guess, wob_guess, tol, max_iter):
    """Bit in contact with the rock (``mode`` DRILLING or STALLED at the start of the step).

    Returns (ok, mode, w, WOB, TOB, WOB_m guess): the drilling solution when it exists (from a
    stall only if the law is bounded at rop = 0+, G12 <= 0), else the stall with the string's
    reaction as WOB (negative: tensile, the caller lifts the bit off).
    """
    if mode == DRILLING or g.g12 <= 0.0:
        status, w, wob, tob, wm = _drilling(
            x0u, x0w, wmat, wob0, p, g, w_guess, wob_guess, tol, max_iter
        )
        if status != 0:
            return status == 1, DRILLING, w, wob, tob, wm
    ok, w, fu, ft = solve_stalled(x0u, x0w, wmat, p, g, w_guess, tol, max_iter)
    return ok, STALLED, w, wob0 - fu, -ft, _wob_of(0.0, w, p)


def mean_wob(rop: float, w: float, params: LawParams) -> float:
    """Mean-law WOB (N) at rate of penetration ``rop`` (m/s) and bit speed ``w`` (rad/s)."""
    return float(_wob_of(rop, w, params))


def consistent_rop(law: BitLaw, wob: float, w: float) -> float:
    """Rate of penetration (m/s) at which the (random) law gives ``wob`` (N) at speed ``w``.

    The initial state of a run: with the mean law it is the forward law; with a random germ
    the scalar equation WOB_r(rop) = wob is solved for its largest root (WOB_r grows with rop
    there). Falls back to the mean law when the random law has no root (germs far from the
    identity).
    """
    p, g = law.params, law.germ
    rop_mean = float(forward_rop(wob, w, p))
    if w == 0.0 or g == GermEntries(1.0, 0.0, 1.0):
        return rop_mean

    def excess(rop):
        return random_forces(mean_wob(rop, w, p), rop, w, p, g)[0] - wob

    hi = float(forward_rop(20.0 * max(wob, 1.0), w, p))
    if not excess(hi) > 0.0:
        return rop_mean
    lo = hi
    while lo > 1.0e-12:
        lo /= SCAN_RATIO
        if excess(lo) < 0.0:
            return bisect(excess, lo, lo * SCAN_RATIO, ROOT_RTOL)
    return rop_mean


def bisect(f, lo: float, hi: float, rtol: float) -> float:
    """The root of the increasing ``f`` in [lo, hi] (0 < lo, f(lo) < 0 <= f(hi)) to ``rtol``
    relative, by bisection."""
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def steady_state(bit_rock: BitRock, wob: float, speed: float) -> tuple[float, float]:
    """Closed-form steady (rop m/s, TOB N m) of the mean law at constant WOB (N), speed (rad/s)."""
    p = BitLaw.from_config(bit_rock).params
    rop = forward_rop(wob, speed, p)
    return float(rop), float(mean_tob(rop, speed, p))
