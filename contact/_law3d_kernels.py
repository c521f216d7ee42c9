"""Numba kernels of the 3D contact: 2D friction, normal stiffness, separation (private).

The validated wrapper is ``contact.law3d.Contact3D``; the derivation of every
formula below is in ``docs/contact3d.md``.  The loops along a sampled path
(``path3d_iso``, ``path3d_iso_force``, ``path3d_aniso``) are in
:mod:`contact._law3d_path_kernels`.

* ``u = (u_x, u_y, u_z)`` [m]; unclipped normal load ``N = n0 + kn u_z`` [N]
  (``u_z > 0`` presses), ``n = max(0, N)``, open for ``N <= 0``; slip limit
  ``R = mu n`` [N].
* ``f = k (u_t - w)`` [N], the tangential force on the ground, ``|f| <= R``;
  slip ``w' = lambda f/|f|``, ``lambda >= 0`` (eqs. 1-3 of Yang & Menq 1998
  with a varying limit).  Open: ``f = 0``, ``w = u_t``.
* A segment between two samples is straight, ``s in [0, 1]``; while closed
  ``R(s) = R_a + R_1 s``.

Isotropic ``k``, exact.  With ``v = k |du|`` and ``phi`` the angle from ``du``
to ``f``, slip obeys ``lambda = (v cos(phi) - R_1)/k`` and
``phi' = -(v / R(s)) sin(phi)``, so ``tan(phi/2) = tan(phi_*/2) exp(-tau)``
with ``tau = (v ds / R_*) log1p(x)/x``, ``x = R_1 ds / R_*`` (the 2D closed
form for ``R_1 = 0``).  ``cos(phi)`` only grows during slip: a segment that
slips does so to its end or until it opens.  Transitions inside a segment:
stick-to-slip (smaller positive root of ``|f_a + k du s|^2 = R(s)^2``),
opening ``s_o = N_a / (N_a - N_b)``, closing ``s_c`` (restart from ``f = 0``;
stick if ``v <= R_1``, else slip along ``du`` with ``|f| = R``).  Slip
interval of length ``ds`` from ``R_*`` to ``R_e``::

    energy = ((v - R_1)/k) (R_* + R_e) ds/2 - (2 R_*^2/k) G(beta)
    slip   = ((v - R_1)/k) ds               - (2 R_*/k)   G(beta/2)
    G(b)   = int_0^tau exp(b t) z/(1 + z) dt,  z = tan^2(phi_*/2) exp(-2 t),  beta = 2 R_1/v

Anisotropic ``k``: backward-Euler return mapping (``contact._law_kernels.return_map``)
to the limit at the segment end; first order.

Phase codes per sample (segment ending there): ``STICK = 0``, ``SLIP = 1``
(slipping at the end), ``OPEN = 2`` (``n = 0``).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_kernel, kernel
from ._law_kernels import return_map
from ._law_safe_kernels import return_map_huge, safe_norm

STICK = 0
SLIP = 1
OPEN = 2

#: Slip limits ``R`` [N] whose square is formed directly (a normal float): the fast stick test
#: ``|f + k du|^2 <= R_b^2 (1 + 4e-14)`` is taken only for ``R_b`` in this band; outside it the
#: segment goes through :func:`closed_iso`, which works in units of the segment's force scale.
R_BAND_LO = 1e-140
R_BAND_HI = 1e140

#: ``G`` is a series in ``z`` below this value of ``z = tan^2(phi/2)`` (53 deg).
Z_SERIES = 0.25
# 8-point Gauss-Legendre rule on [-1, 1]
_GL_X = np.array([-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                  0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363])
_GL_W = np.array([0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                  0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763])


@inline_kernel
def log1p_over(x):
    """``log1p(x) / x`` for ``x > -1`` (1 at ``x = 0``); Taylor series for ``|x| < 1e-2``."""
    if -1e-2 < x < 1e-2:
        return 1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - x * (0.2 - x * (
            1.0 / 6.0 - x * (1.0 / 7.0 - x * (0.125 - x * (1.0 / 9.0))))))))
    return math.log1p(x) / x


@kernel
def _g_series(z, beta, T, E, omE, Xh, omXh):
    """``(G(beta), G(beta/2))`` on ``[0, T]``, ``z = tan^2(phi/2) <= 1/4`` at 0: the series
    ``sum_m (-1)^(m+1) z^m (1 - X Y^m)/(2m - b)``, ``Y = E^2``, ``X = exp(b T)``.

    ``E = exp(-T)``, ``omE = 1 - E``, ``Xh = exp(beta T/2)``, ``omXh = 1 - Xh``
    (``T = inf``: ``E = Xh = 0``); terms stop below ``1e-17 T``.
    """
    Y = E * E
    omY = omE * (1.0 + E)
    Xb = Xh * Xh
    omXb = omXh * (1.0 + Xh)
    d = 2.0 - beta
    # m = 1; 1 - Xb Y = (1 - Xh E)(1 + Xh E) stays accurate as 2 - beta -> 0
    a = omXh + Xh * omE
    sb = z * (a * (1.0 + Xh * E) / d) if d > 0.0 else z * T
    sh = z * (omXh + Xh * omY) / (2.0 - 0.5 * beta)
    zm = z     # |term| <= z^m T
    bm = omY   # 1 - Y^m
    Ym = Y     # Y^m
    m2 = 2.0   # 2 m
    sign = 1.0
    while zm * z > 1e-17:
        m2 += 2.0
        zm *= z
        sign = -sign
        bm += Ym * omY
        Ym *= Y
        db = m2 - beta
        dh = m2 - 0.5 * beta
        r = sign * zm / (db * dh)
        sb += (omXb + Xb * bm) * dh * r
        sh += (omXh + Xh * bm) * db * r
    return sb, sh


@inline_kernel
def _g_exp(b, T, bT):
    """``int_0^T exp(b t) dt`` (``bT = b T``; ``T = inf`` with ``b < 0``: ``-1/b``)."""
    if b == 0.0:
        return T
    return math.expm1(bT) / b


@kernel
def _g_pair(z0, beta, T, bT, E, omE, Xh, omXh):
    """``(G(beta), G(beta/2))`` from ``z0 = tan^2(phi_*/2)``; ``bT = beta T``, rest as :func:`_g_series`.

    Where ``z > Z_SERIES`` the integrand (analytic for ``|Im t| < pi/2``) is
    integrated by 8-point Gauss-Legendre panels of width ``<= 0.5`` and
    ``<= 2/|beta|``, cut where ``exp(beta t/2) < 1e-20``; then the series.
    """
    if z0 == 0.0:
        return 0.0, 0.0
    if math.isinf(z0):
        # f against du (phi = pi, an equilibrium of the slip ODE): z / (1 + z) = 1 throughout,
        # G(b) = expm1(b T) / b (the panels below would run to 92 / |beta|: unbounded time)
        return _g_exp(beta, T, bT), _g_exp(0.5 * beta, T, 0.5 * bT)
    if z0 <= Z_SERIES:
        return _g_series(z0, beta, T, E, omE, Xh, omXh)
    ts = 0.5 * math.log(z0 / Z_SERIES)  # where z = Z_SERIES (inf for z0 = inf)
    tq = min(ts, T)
    if beta < 0.0:
        tq = min(tq, 92.0 / -beta)
    h = 0.5 if abs(beta) <= 4.0 else 2.0 / abs(beta)
    npan = int(math.ceil(tq / h))
    gb = 0.0
    gh = 0.0
    if npan > 0:
        h = tq / npan
        for j in range(npan):
            for i in range(8):
                t = (j + 0.5 * (1.0 + _GL_X[i])) * h
                q = math.exp(0.5 * beta * t)
                w = _GL_W[i] / (1.0 + math.exp(2.0 * t) / z0)
                gb += w * q * q
                gh += w * q
        gb *= 0.5 * h
        gh *= 0.5 * h
    if tq < ts:
        return gb, gh  # the interval ended, or the rest is below 1e-20
    Tr = T - ts
    bTr = bT - beta * ts
    if math.isinf(Tr):
        sb, sh = _g_series(Z_SERIES, beta, Tr, 0.0, 1.0, 0.0, 1.0)
    else:
        sb, sh = _g_series(Z_SERIES, beta, Tr, math.exp(-Tr), -math.expm1(-Tr),
                           math.exp(0.5 * bTr), -math.expm1(0.5 * bTr))
    eh = math.exp(0.5 * beta * ts)
    return gb + eh * eh * sb, gh + eh * sh


@kernel
def slip_integrals(x0, y0, L, r1, Rs, re, ds, tau, bT, em):
    """Dimensionless ``(slip, energy)`` of a slip interval (times ``S/k``, ``S^2/k``).

    Unit force direction at the start at angle ``phi_*`` from ``du``
    (``x0 = cos``, ``y0 = sin``), ``L = v/S``, ``r1 = R_1/S``, limits ``Rs``,
    ``re`` (divided by the force scale ``S``), length ``ds``, ``tau``, ``bT =
    beta tau = 2 ln(re/Rs)``, ``em = exp(-tau) - 1`` (``tau = inf``: opening).
    Clipped at 0 (round-off).
    """
    if x0 >= 0.0:
        z0 = (y0 / (1.0 + x0)) ** 2  # tan^2(phi_*/2)
    elif y0 != 0.0:
        z0 = ((1.0 - x0) / y0) ** 2
    else:
        z0 = math.inf
    omXh = (Rs - re) / Rs
    gb, gh = _g_pair(z0, 2.0 * r1 / L, tau, bT, 1.0 + em, -em, 1.0 - omXh, omXh)
    slip = max(0.0, (L - r1) * ds - 2.0 * Rs * gh)
    en = max(0.0, 0.5 * (L - r1) * (Rs + re) * ds - 2.0 * Rs * Rs * gb)
    return slip, en


@inline_kernel
def _moebius(x0, y0, dx, dy, em):
    """Direction ``c d + s d_perp`` with ``tan(phi/2)`` scaled by ``E = 1 + em``, from ``(cos, sin)``
    ``(x0, y0)`` of ``phi``: the map ``(B + A x0 + 2 i E y0) / (A + B x0)`` of ``contact._law_kernels``."""
    E = 1.0 + em
    B = -em * (2.0 + em)   # 1 - E^2
    A = 2.0 - B
    r = 1.0 / (A + B * x0)
    c = (B + A * x0) * r
    s = 2.0 * E * y0 * r
    return c * dx - s * dy, c * dy + s * dx


@kernel
def _slip_phase(ex, ey, Vx, Vy, k, S, Rs, re, r1, ds, opens, want, Re):
    """Slip from the stick-to-slip point to the end ``ds`` later of the closed part.

    Forces divided by the scale ``S`` [N]: ``e`` the unit direction of ``f``
    at the crossing, ``V = k du / S``, ``Rs``, ``re`` the limit there and at the
    end, ``r1 = R_1 / S``; ``opens``: the end is an opening (``re = 0``); ``Re`` the end limit
    [N] (``re S`` to round-off; the end force is ``Re`` times a unit vector, so ``|f| <= mu n``
    holds also where ``re`` under- or overflows).  Returns dimensional ``(fx, fy, slip, energy)`` (the last two with ``want``).
    """
    L = safe_norm(Vx, Vy)  # |V| may be far below 1 (1e-200): no square of it alone
    if L == 0.0:
        # pure normal motion: f scales back radially with R (slip along f)
        slip = (Rs - re) * (S / k) if want else 0.0
        en = (0.5 * (Rs - re) * (Rs + re) * S) * (S / k) if want else 0.0  # S^2 may overflow
        return Re * ex, Re * ey, slip, en
    dx = Vx / L
    dy = Vy / L
    if not Rs > 0.0:
        # the limit at the crossing underflowed against S (a load rising from 1e-300 of the
        # force scale, f = 0 there): the closing case, phi = 0 throughout (tau = inf)
        slip = max(0.0, (L - r1) * ds) * (S / k) if want else 0.0
        en = (0.5 * max(0.0, (L - r1) * ds) * re * S) * (S / k) if want else 0.0
        if opens:
            return 0.0, 0.0, slip, en
        return Re * dx, Re * dy, slip, en
    x0 = dx * ex + dy * ey
    y0 = dx * ey - dy * ex
    xr = r1 * ds / Rs
    if opens or not xr > -1.0:
        # an opening, or a limit that reaches 0 at the end by round-off (re = 0, xr <= -1)
        tau = math.inf
        bT = -math.inf
        em = -1.0
    else:
        lo = log1p_over(xr)
        tau = (L * ds / Rs) * lo
        bT = 2.0 * xr * lo
        em = math.expm1(-tau)
    slip = 0.0
    en = 0.0
    if want:
        slip, en = slip_integrals(x0, y0, L, r1, Rs, re, ds, tau, bT, em)
        slip *= S / k
        en = (en * S) * (S / k)  # S^2 alone may overflow (S = k |du| = 1e157)
    if opens:
        return 0.0, 0.0, slip, en
    nx, ny = _moebius(x0, y0, dx, dy, em)
    return Re * nx, Re * ny, slip, en


@kernel
def closed_iso(fx, fy, dux, duy, k, Ra, R1, se, opens, want, Rb):
    """Closed contact on ``[0, se]``, isotropic ``k``: ``R(s) = Ra + R1 s``, ``Ra > 0``.

    ``opens``: ``R(se) = 0`` (the contact opens at ``se``); else ``se = 1`` and ``Rb = mu N_b``
    [N] is the limit there, formed by the caller: ``Ra + R1`` may lose digits to cancellation
    (``N_b`` 1e-7 of ``N_a``), so the end force is scaled to ``Rb`` itself.
    Returns ``(fx, fy, slip, energy, slipping)`` at ``se``.
    """
    vx = k * dux
    vy = k * duy
    S = max(Ra, abs(vx) + abs(vy), abs(R1), abs(fx) + abs(fy))
    iS = 1.0 / S
    gx = fx * iS
    gy = fy * iS
    Vx = vx * iS
    Vy = vy * iS
    ra = Ra * iS
    r1 = R1 * iS
    slip = 0.0
    en = 0.0
    g2 = gx * gx + gy * gy
    ra2 = ra * ra
    if g2 > ra2:
        # above the limit by round-off: radial return (exact for isotropic k)
        gn = safe_norm(gx, gy)
        if want:
            slip = (gn - ra) * (S / k)
            en = (ra * (gn - ra) * S) * (S / k)
        gx *= ra / gn
        gy *= ra / gn
        g2 = ra2
    p = gx * Vx + gy * Vy
    if g2 >= ra2 * (1.0 - 1e-14) and p > ra * r1:
        sst = 0.0  # on the limit and lambda(0) > 0: slips from the start
    else:
        # |g + V s|^2 = (ra + r1 s)^2: A s^2 + 2 B s + C = 0 with C <= 0; the
        # smaller positive root (the other has R < 0, beyond an opening)
        A = Vx * Vx + Vy * Vy - r1 * r1
        B = p - ra * r1
        C = min(g2 - ra2, 0.0)
        # B^2 - A C = |ra V - r1 g|^2 - (V x g)^2, without the cancellation of
        # the double root at an opening with f = 0 there (e.g. f = du = 0)
        wx = ra * Vx - r1 * gx
        wy = ra * Vy - r1 * gy
        q = Vx * gy - Vy * gx
        D2 = wx * wx + wy * wy - q * q
        sst = math.inf
        if B > 0.0:
            if D2 >= 0.0:
                sst = -C / (B + math.sqrt(D2))
        elif A > 0.0:
            sst = (math.sqrt(max(D2, 0.0)) - B) / A
    if not sst < se:
        if opens:
            return 0.0, 0.0, slip, en, False
        hx = gx + Vx * se
        hy = gy + Vy * se
        hn = safe_norm(hx, hy)
        rb = Rb * iS
        if hn > rb:
            # no crossing to round-off of the segment's scale S, but outside the end limit by it
            # (a limit falling to 1e-7 of its start): keep |f| <= mu n_b
            hx *= rb / hn
            hy *= rb / hn
        return hx * S, hy * S, slip, en, False
    gsx = gx + Vx * sst
    gsy = gy + Vy * sst
    gn = safe_norm(gsx, gsy)
    if gn > 0.0:
        ex = gsx / gn
        ey = gsy / gn
    else:
        L = safe_norm(Vx, Vy)
        ex = Vx / L
        ey = Vy / L
    re = 0.0 if opens else Rb * iS
    nfx, nfy, sl, de = _slip_phase(ex, ey, Vx, Vy, k, S, ra + r1 * sst, re, r1, se - sst, opens, want,
                                   0.0 if opens else Rb)
    return nfx, nfy, slip + sl, en + de, not opens


@inline_kernel
def segment3d_iso(fx, fy, dux, duy, k, mu, Na, Nb, want):
    """Exact update over one straight segment, isotropic ``k`` [N/m], ``mu > 0``.

    ``f`` [N] at the start, increment ``du`` [m], unclipped normal loads
    ``Na``, ``Nb`` [N] at both ends.  Returns ``(fx, fy, slip, energy, phase)``:
    ``slip`` [m] is the travel of the slip point (also while open), ``energy``
    [J] the friction work (both only with ``want``).
    """
    if Na > 0.0 and Nb > 0.0:
        Rb = mu * Nb
        tx = fx + k * dux
        ty = fy + k * duy
        if (R_BAND_LO < Rb < R_BAND_HI and tx * tx + ty * ty <= Rb * Rb * (1.0 + 4e-14)) or (
                abs(tx) + abs(ty) <= Rb):
            # |f(s)| - R(s) is convex in s: inside at both ends = stick throughout (outside
            # the band Rb^2 under- or overflows: the test without squares, |t| <= |t_x| + |t_y|,
            # else closed_iso decides, in scaled units)
            return tx, ty, 0.0, 0.0, STICK
        Ra = mu * Na
        nfx, nfy, sl, en, sliding = closed_iso(fx, fy, dux, duy, k, Ra, Rb - Ra, 1.0, False, want, Rb)
        return nfx, nfy, sl, en, SLIP if sliding else STICK
    dl = safe_norm(dux, duy) if want else 0.0
    if Na > 0.0:
        so = Na / (Na - Nb)  # opens at so
        _, _, sl, en, _ = closed_iso(fx, fy, dux, duy, k, mu * Na, mu * (Nb - Na), so, True, want, 0.0)
        return 0.0, 0.0, sl + (1.0 - so) * dl, en, OPEN
    if Nb > 0.0:
        # closes at sc and restarts from f = 0 with R = R1 (s - sc)
        sc = Na / (Na - Nb)
        rem = 1.0 - sc
        R1 = mu * (Nb - Na)
        # |du| without squaring du alone: kt = 1e170, |du| = 4e-170 squares to 0, which made
        # v = 0 and reported a force 4 mu n as stick (issue 19)
        d = safe_norm(dux, duy)
        v = k * d
        if v <= R1:
            return k * dux * rem, k * duy * rem, sc * dl, 0.0, STICK
        lam = (d - R1 / k) * rem  # slip along du (phi = 0 throughout); v itself may overflow
        Rb = mu * Nb
        return Rb * (dux / d), Rb * (duy / d), sc * dl + lam, 0.5 * lam * Rb, SLIP
    return 0.0, 0.0, dl, 0.0, OPEN


@inline_kernel
def segment3d_aniso(fx, fy, dux, duy, kxx, kxy, kyy, c, s, k1, k2, ixx, ixy, iyy, mu, Na, Nb):
    """Backward-Euler update over one straight segment, SPD ``k`` (``mu > 0``).

    ``k``, its eigen-decomposition ``c, s, k1, k2`` (as ``segment_aniso``) and
    ``k^-1 = [[ixx, ixy], [ixy, iyy]]``.  Closed at the end: the trial force
    ``f + k du`` (from 0 at the closing point) is returned to ``R_b = mu Nb``
    (``return_map``), energy ``gamma R_b^2``.  Open at the end: ``f = 0``, the
    elastic energy ``f.k^-1 f/2`` is dissipated.  Returns ``(fx, fy, slip, energy, phase)``.
    """
    if not Nb > 0.0:
        if Na > 0.0:
            wx = dux + ixx * fx + ixy * fy   # w jumps to u_b: dw = du + k^-1 f
            wy = duy + ixy * fx + iyy * fy
            en = 0.5 * (fx * (ixx * fx + ixy * fy) + fy * (ixy * fx + iyy * fy))
            return 0.0, 0.0, safe_norm(wx, wy), en, OPEN
        return 0.0, 0.0, safe_norm(dux, duy), 0.0, OPEN
    slip = 0.0
    if not Na > 0.0:
        sc = Na / (Na - Nb)
        slip = sc * safe_norm(dux, duy)
        fx = 0.0
        fy = 0.0
        dux *= 1.0 - sc
        duy *= 1.0 - sc
    F = mu * Nb
    kx = kxx * dux + kxy * duy
    ky = kxy * dux + kyy * duy
    if F < 1e-300:
        # 1/F overflows (mu n underflowed, e.g. mu = 1e-250 at a load of 1e-9 N): a limit below
        # the float range of every force here; radial return in N, slip dw = du - k^-1 df
        tx = fx + kx
        ty = fy + ky
        tn = safe_norm(tx, ty)
        if tn <= F:
            return tx, ty, slip, 0.0, STICK
        nfx = F * (tx / tn)
        nfy = F * (ty / tn)
        gx = nfx - fx
        gy = nfy - fy
        sl = safe_norm(dux - (ixx * gx + ixy * gy), duy - (ixy * gx + iyy * gy))
        return nfx, nfy, slip + sl, F * sl, SLIP
    iF = 1.0 / F  # dimensionless forces f / R_b, as segment_aniso
    # the trial in N first, then scaled: the stick test judges the force it returns (f and k du
    # of 1e24 N that cancel to 5e8 N passed as 0 in f/F + (k du)/F against F = 3e-279 N)
    Tx = fx + kx
    Ty = fy + ky
    tx = Tx * iF
    ty = Ty * iF
    t2 = tx * tx + ty * ty
    if t2 <= 1.0:
        return Tx, Ty, slip, 0.0, STICK
    if not t2 < 1e300:
        # beyond ~1e150 elastic ranges (t^2 overflows): the return map's exact limit, as the 2D
        # contact's overflow-safe kernel (a NaN stays NaN: non-finite input is reported)
        nx, ny, g = return_map_huge(fx, fy, dux, duy, c, s, k1, k2, F)
        return F * nx, F * ny, slip + g, F * g, SLIP
    nx, ny, g = return_map(tx, ty, c, s, k1, k2, 1.0)
    if not g > 0.0:
        # trial on the limit to round-off (standing still after a slip)
        return F * nx, F * ny, slip, 0.0, STICK
    return F * nx, F * ny, slip + g * F, g * F * F, SLIP
