"""The compiled pipeline: points, curvature, regions, RANSAC per region, filter, final fits.

Everything here works on plain float arrays; the Python API in ``detector.core`` wraps it.
Randomness comes from a 64-bit seed (drawn by the caller from its generator) feeding an
xorshift64* stream local to each call, so results are reproducible and no global RNG is touched.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mine_nav_common.layout import Field, Layout
from mine_nav_common.streams import uniform as _uniform

# Line record fields (one row per side in the ``lines`` output, and per region).
L_VALID, L_DIST, L_ANGLE, L_X0, L_Y0, L_X1, L_Y1, L_NINL, L_RATIO, L_RMS, L_VDD, L_VDA, L_VAA, L_NPTS, L_AHEAD = range(
    15
)
LINE_FIELDS = 15
# Region record fields.
R_START, R_END, R_STATUS = 0, 1, 2  # then a line record from column 3
REGION_FIELDS = 3 + LINE_FIELDS
# Region status codes.
NO_LINE, BAD_HEADING, BAD_DISTANCE, LEFT, RIGHT, DISAGREES = 0, 1, 2, 3, 4, 5
# The feature vector of ``EdgeResult.features`` (exported as ``detector.FEATURES``); ``features_kernel``
# below writes it, by these names. Distances are over the range scale s, angles relative to the heading.
FEATURES = Layout(
    [
        Field("left_valid", 0, 1, "1 when the left edge is found"),
        Field("left_distance", 0, 1, "perpendicular distance to the left edge / s"),
        Field("left_angle", -1, 1, "direction of the left edge / (pi/2)"),
        Field("right_valid", 0, 1, "1 when the right edge is found"),
        Field("right_distance", 0, 1, "perpendicular distance to the right edge / s"),
        Field("right_angle", -1, 1, "direction of the right edge / (pi/2)"),
        Field("width", 0, 1, "roadway width d_L + d_R / (2 s), both edges"),
        Field("centre_offset", -1, 1, "roadway centre across the heading, left +, / s, both edges"),
        Field("centre_heading", -1, 1, "direction of the centre line / (pi/2), both edges"),
        Field("left_free_ahead", 0, 1, "how far ahead the left edge runs without a gap / s"),
        Field("right_free_ahead", 0, 1, "how far ahead the right edge runs without a gap / s"),
    ]
)
N_FEATURES = FEATURES.size
_SIDE_FIELDS = (
    (FEATURES.left_valid, FEATURES.left_distance, FEATURES.left_angle, FEATURES.left_free_ahead),
    (FEATURES.right_valid, FEATURES.right_distance, FEATURES.right_angle, FEATURES.right_free_ahead),
)
_WIDTH, _OFFSET, _CENTRE = FEATURES.width, FEATURES.centre_offset, FEATURES.centre_heading


@numba.njit(cache=True, fastmath=True)
def _tls(px, py, idx, n, nx, ny, c, thr, mask):
    """Total-least-squares refit on the inliers of line (nx, ny, c); returns the new line and count."""
    sx = sy = 0.0
    m = 0
    for q in range(n):
        k = idx[q]
        inl = abs(nx * px[k] + ny * py[k] - c) < thr
        mask[q] = inl
        if inl:
            sx += px[k]
            sy += py[k]
            m += 1
    if m < 2:
        return nx, ny, c, m
    mx, my = sx / m, sy / m
    sxx = syy = sxy = 0.0
    for q in range(n):
        if mask[q]:
            dx, dy = px[idx[q]] - mx, py[idx[q]] - my
            sxx += dx * dx
            syy += dy * dy
            sxy += dx * dy
    phi = 0.5 * math.atan2(2.0 * sxy, sxx - syy)  # principal (line) direction
    nx2, ny2 = -math.sin(phi), math.cos(phi)
    return nx2, ny2, nx2 * mx + ny2 * my, m


@numba.njit(cache=True)
def _fit_line(px, py, idx, n, prm, state, rec):
    """RANSAC + TLS line through points ``idx[:n]``; fills a line record. Returns True if accepted."""
    thr, max_trials, stop_p = prm[7], int(prm[8]), prm[9]
    min_inl, min_len, min_sd = prm[10], prm[11], prm[12]
    for f in range(LINE_FIELDS):
        rec[f] = 0.0
    rec[L_NPTS] = n
    if n < 2:
        return False
    best = -1
    bnx = bny = bc = 0.0
    needed = max_trials
    t = 0
    # the points gathered in order, so that counting a hypothesis' inliers runs in SIMD
    gx = np.empty(n)
    gy = np.empty(n)
    for q in range(n):
        gx[q] = px[idx[q]]
        gy[q] = py[idx[q]]
    while t < needed:
        t += 1
        i = int(_uniform(state) * n)
        j = int(_uniform(state) * n)
        dx, dy = gx[j] - gx[i], gy[j] - gy[i]
        ln = math.sqrt(dx * dx + dy * dy)
        if ln < min_sd:  # degenerate sample: identical or nearly identical points
            continue
        nx, ny = -dy / ln, dx / ln
        c = nx * gx[i] + ny * gy[i]
        cnt = 0
        for q in range(n):
            cnt += abs(nx * gx[q] + ny * gy[q] - c) < thr
        if cnt > best:
            best, bnx, bny, bc = cnt, nx, ny, c
            w = cnt / n
            if w >= 1.0:
                break
            denom = math.log(1.0 - w * w)
            if denom < 0.0:
                needed = min(max_trials, math.ceil(math.log(1.0 - stop_p) / denom))
    if best < 2:
        return False
    mask = np.zeros(n, dtype=np.bool_)
    nx, ny, c = bnx, bny, bc
    m = 0
    for _ in range(2):
        nx, ny, c, m = _tls(px, py, idx, n, nx, ny, c, thr, mask)
    # final inliers of the refitted line
    m = 0
    for q in range(n):
        k = idx[q]
        mask[q] = abs(nx * px[k] + ny * py[k] - c) < thr
        if mask[q]:
            m += 1
    if m < max(min_inl, 2):
        return False
    if c < 0.0:
        nx, ny, c = -nx, -ny, -c
    ux, uy = -ny, nx  # direction: normal rotated +90 deg
    tmin, tmax, st, stt, ss = 1e300, -1e300, 0.0, 0.0, 0.0
    for q in range(n):
        if mask[q]:
            k = idx[q]
            tt = ux * px[k] + uy * py[k]
            r = nx * px[k] + ny * py[k] - c
            tmin, tmax = min(tmin, tt), max(tmax, tt)
            st += tt
            stt += tt * tt
            ss += r * r
    if tmax - tmin < min_len:
        return False
    tbar = st / m
    s_tt = max(stt - m * tbar * tbar, 1e-12)
    sigma2 = ss / max(m - 2, 1)
    angle = math.atan2(uy, ux)
    if angle <= -0.5 * math.pi:
        angle += math.pi
    elif angle > 0.5 * math.pi:
        angle -= math.pi
    rec[L_VALID] = 1.0
    rec[L_DIST] = c
    rec[L_ANGLE] = angle
    rec[L_X0], rec[L_Y0] = c * nx + tmin * ux, c * ny + tmin * uy
    rec[L_X1], rec[L_Y1] = c * nx + tmax * ux, c * ny + tmax * uy
    rec[L_NINL] = m
    rec[L_RATIO] = m / n
    rec[L_RMS] = math.sqrt(ss / m)
    rec[L_VDD] = sigma2 * (1.0 / m + tbar * tbar / s_tt)
    rec[L_VDA] = sigma2 * tbar / s_tt
    rec[L_VAA] = sigma2 / s_tt
    return True


@numba.njit(cache=True)
def _free_ahead(px, py, idx, n, rec, heading, thr, gabs, grel):
    """How far ahead (along the heading) the edge runs without a gap, from abeam of the sensor, m.

    Walks the line's inliers forward from the one nearest abeam; a gap wider than the scan's gap
    threshold ends the run (a junction mouth or the end of the wall). The points come in scan
    order, in which a line's inliers are monotonic along it, so no sort is needed.
    """
    ux, uy = math.cos(rec[L_ANGLE]), math.sin(rec[L_ANGLE])
    if ux * math.cos(heading) + uy * math.sin(heading) < 0.0:
        ux, uy = -ux, -uy
    nx, ny = -uy, ux
    c = nx * rec[L_X0] + ny * rec[L_Y0]
    start, nearest = -1, np.inf
    first = last = 0.0
    for q in range(n):
        k = idx[q]
        if abs(nx * px[k] + ny * py[k] - c) < thr:
            a = ux * px[k] + uy * py[k]
            if start < 0:
                first = a
            last = a
            if abs(a) < nearest:
                start, nearest = q, abs(a)
    if start < 0:
        return 0.0
    reach = ux * px[idx[start]] + uy * py[idx[start]]
    if reach > gabs:  # the wall begins ahead of the sensor: no run from abeam
        return 0.0
    step = 1 if last > first else -1
    q = start + step
    while 0 <= q < n:
        k = idx[q]
        if abs(nx * px[k] + ny * py[k] - c) < thr:
            a = ux * px[k] + uy * py[k]
            if a - reach > gabs + grel * abs(a) + 1.0:
                break
            reach = max(reach, a)
        q += step
    return max(reach, 0.0)


@numba.njit(cache=True)
def detect_kernel(ranges, cos_a, sin_a, heading, prm, seed, lines, regions, labels):
    """Run the pipeline on one scan given its ranges and the cosines and sines of its beam angles.

    Outputs: ``lines`` (2, LINE_FIELDS), left then right; ``regions`` (R, REGION_FIELDS);
    ``labels`` (n,) region index of each beam (-1: invalid or a break point).
    Returns (number of regions, number of valid points).
    """
    rmin, rmax, k, cthr = prm[0], prm[1], int(prm[2]), prm[3]
    gabs, grel, minreg = prm[4], prm[5], int(prm[6])
    thr, htol, dmin, wmin, wmax, wtol = prm[7], prm[13], prm[14], prm[15], prm[16], prm[17]
    mdist, mang, base = prm[18], prm[19], prm[20]
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed) | np.uint64(1)
    n = ranges.shape[0]
    px = np.empty(n)
    py = np.empty(n)
    rr = np.empty(n)
    orig = np.empty(n, dtype=np.int64)
    nv = 0
    for i in range(n):
        labels[i] = -1
        r = ranges[i]
        if math.isfinite(r) and math.isfinite(cos_a[i]) and r > rmin and r < rmax:
            px[nv], py[nv], rr[nv], orig[nv] = r * cos_a[i], r * sin_a[i], r, i
            nv += 1
    for s in range(2):
        for f in range(LINE_FIELDS):
            lines[s, f] = 0.0
    # breaks at range gaps: brk[i] means point i starts a new span
    brk = np.zeros(nv, dtype=np.bool_)
    for i in range(1, nv):
        dx, dy = px[i] - px[i - 1], py[i] - py[i - 1]
        if dx * dx + dy * dy > (gabs + grel * max(rr[i], rr[i - 1])) ** 2:
            brk[i] = True
    # curvature as the turning angle over the window, within a span: angle > cthr without atan2
    tan_thr = math.tan(cthr) if cthr < 0.5 * math.pi else np.inf
    edge = np.zeros(nv, dtype=np.bool_)
    base2 = base * base
    kmax = 8 * k
    # each span's first and last point (the window stops there)
    span_lo = np.empty(nv, dtype=np.int64)
    span_hi = np.empty(nv, dtype=np.int64)
    for i in range(nv):
        span_lo[i] = i if i == 0 or brk[i] else span_lo[i - 1]
    for i in range(nv - 1, -1, -1):
        span_hi[i] = i if i == nv - 1 or brk[i + 1] else span_hi[i + 1]
    for i in range(nv):
        # k points either side, extended until they are at least ``base`` away (dense or close
        # returns would otherwise turn range noise into curvature), within the span and kmax
        stop = max(span_lo[i], i - kmax)
        lo = max(i - k, stop)
        while lo > stop and (px[lo] - px[i]) ** 2 + (py[lo] - py[i]) ** 2 < base2:
            lo -= 1
        stop = min(span_hi[i], i + kmax)
        hi = min(i + k, stop)
        while hi < stop and (px[hi] - px[i]) ** 2 + (py[hi] - py[i]) ** 2 < base2:
            hi += 1
        if lo == i or hi == i:
            continue
        ax, ay = px[i] - px[lo], py[i] - py[lo]
        bx, by = px[hi] - px[i], py[hi] - py[i]
        dot, cross = ax * bx + ay * by, abs(ax * by - ay * bx)
        if dot <= 0.0 or cross > tan_thr * dot:
            edge[i] = True
    # regions: runs of low-curvature points between breaks
    nreg = 0
    idx = np.empty(nv, dtype=np.int64)
    start = -1
    side_idx = np.empty((2, nv), dtype=np.int64)
    side_n = np.zeros(2, dtype=np.int64)
    first = np.empty(regions.shape[0], dtype=np.int64)
    count = np.empty(regions.shape[0], dtype=np.int64)
    rec = np.empty(LINE_FIELDS)
    for i in range(nv + 1):
        close = i == nv or edge[i] or brk[i]
        if close and start >= 0:
            m = i - start
            if m >= minreg and nreg < regions.shape[0]:
                for q in range(m):
                    idx[q] = start + q
                ok = _fit_line(px, py, idx, m, prm, state, rec)
                status = NO_LINE
                if ok:
                    diff = rec[L_ANGLE] - heading
                    diff = (diff + 0.5 * math.pi) % math.pi - 0.5 * math.pi
                    if abs(diff) > htol:
                        status = BAD_HEADING
                    elif rec[L_DIST] < dmin or rec[L_DIST] > wmax:
                        status = BAD_DISTANCE
                    else:
                        # side: where the line crosses the sensor's lateral axis, i.e. the foot of the
                        # perpendicular from the sensor (not the extent's midpoint, which a yawed
                        # sensor can see across the heading axis)
                        ux, uy = math.cos(rec[L_ANGLE]), math.sin(rec[L_ANGLE])
                        along = rec[L_X0] * ux + rec[L_Y0] * uy
                        fx, fy = rec[L_X0] - along * ux, rec[L_Y0] - along * uy
                        lateral = math.cos(heading) * fy - math.sin(heading) * fx
                        status = LEFT if lateral > 0 else RIGHT
                first[nreg], count[nreg] = start, m
                regions[nreg, R_START] = orig[start]
                regions[nreg, R_END] = orig[i - 1]
                regions[nreg, R_STATUS] = status
                for f in range(LINE_FIELDS):
                    regions[nreg, 3 + f] = rec[f]
                for q in range(m):
                    labels[orig[start + q]] = nreg
                nreg += 1
            start = -1
        if i < nv and not edge[i] and start < 0:
            start = i
    # merge, per side, the inliers of the kept region lines that agree with the side's dominant
    # line: the nearest of the well-supported ones (>= 30 % of the side's most inliers), since the
    # roadway edge is the nearest wall; a parallel wall farther out (a bulge, a branch) is left out
    for s in range(2):
        status_s = LEFT if s == 0 else RIGHT
        most = 0.0
        for r in range(nreg):
            if regions[r, R_STATUS] == status_s:
                most = max(most, regions[r, 3 + L_NINL])
        best, best_d = -1, np.inf
        for r in range(nreg):
            if (
                regions[r, R_STATUS] == status_s
                and regions[r, 3 + L_NINL] >= 0.3 * most
                and regions[r, 3 + L_DIST] < best_d
            ):
                best, best_d = r, regions[r, 3 + L_DIST]
        if best < 0:
            continue
        d0, a0 = regions[best, 3 + L_DIST], regions[best, 3 + L_ANGLE]
        for r in range(nreg):
            if regions[r, R_STATUS] != status_s:
                continue
            da = (regions[r, 3 + L_ANGLE] - a0 + 0.5 * math.pi) % math.pi - 0.5 * math.pi
            if abs(regions[r, 3 + L_DIST] - d0) > mdist or abs(da) > mang:
                regions[r, R_STATUS] = DISAGREES
                continue
            ang = regions[r, 3 + L_ANGLE]
            nx, ny = -math.sin(ang), math.cos(ang)
            c = nx * regions[r, 3 + L_X0] + ny * regions[r, 3 + L_Y0]
            for q in range(first[r], first[r] + count[r]):
                if abs(nx * px[q] + ny * py[q] - c) < thr:
                    side_idx[s, side_n[s]] = q
                    side_n[s] += 1
    # final edges: RANSAC over the merged points of each side
    for s in range(2):
        if side_n[s] > 0:
            if _fit_line(px, py, side_idx[s], side_n[s], prm, state, rec):
                rec[L_AHEAD] = _free_ahead(px, py, side_idx[s], side_n[s], rec, heading, thr, gabs, grel)
            for f in range(LINE_FIELDS):
                lines[s, f] = rec[f]
            lines[s, L_NPTS] = side_n[s]
    # design-width check: two edges too close or too far apart cannot bound one roadway
    if lines[0, L_VALID] > 0 and lines[1, L_VALID] > 0:
        width = lines[0, L_DIST] + lines[1, L_DIST]
        if width < wmin * (1.0 - wtol) or width > wmax * (1.0 + wtol):
            weak = 0 if lines[0, L_NINL] < lines[1, L_NINL] else 1
            lines[weak, L_VALID] = 0.0
    return nreg, nv


@numba.njit(cache=True)
def features_kernel(lines, heading, scale, out):
    """The feature vector ``FEATURES`` (of ``EdgeResult.features``) from the two line records."""
    half_pi = 0.5 * math.pi
    for f in range(N_FEATURES):
        out[f] = 0.0
    for s in range(2):
        valid, dist, angle, ahead = _SIDE_FIELDS[s]
        if lines[s, L_VALID] > 0:
            out[valid] = 1.0
            out[dist] = min(lines[s, L_DIST] / scale, 1.0)
            d = lines[s, L_ANGLE] - heading
            out[angle] = ((d + half_pi) % math.pi - half_pi) / half_pi
            out[ahead] = min(1.0, lines[s, L_AHEAD] / scale)
    if lines[0, L_VALID] > 0 and lines[1, L_VALID] > 0:
        out[_WIDTH] = min((lines[0, L_DIST] + lines[1, L_DIST]) / (2.0 * scale), 1.0)
        out[_OFFSET] = max(-1.0, min(1.0, 0.5 * (lines[0, L_DIST] - lines[1, L_DIST]) / scale))
        out[_CENTRE] = 0.5 * (out[_SIDE_FIELDS[0][2]] + out[_SIDE_FIELDS[1][2]])


@numba.njit(cache=True)
def batch_kernel(ranges, cos_a, sin_a, heading, prm, seeds, lines, regions, labels, counts):
    """``detect_kernel`` over a batch of scans (B, n) with angle cosines and sines (B, n)."""
    for b in range(ranges.shape[0]):
        nreg, nv = detect_kernel(
            ranges[b], cos_a[b], sin_a[b], heading[b], prm, seeds[b], lines[b], regions[b], labels[b]
        )
        counts[b, 0], counts[b, 1] = nreg, nv
