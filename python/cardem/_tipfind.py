"""The spiral-tip algorithms behind cardem.tips (which re-exports them;
docs/analysis.md, "Spiral tips").

Method A, the paper's (section 3): each cell is put in one of four classes
by the sign of dV/dt and by V against an isovalue I,
    class = 2 * (dV/dt >= 0) + (V >= I)
      0: V < I, falling   1: V >= I, falling   2: V < I, rising/flat
      3: V >= I, rising;
a cell is a candidate when all four classes occur among the cells within
r of it (itself included); candidates connected within r form one tip at
their centroid. The pairs of cells within r are found once with a
KD-tree (the layout does not move); per snapshot only the pairs whose two
cells differ in class are visited.

Method B, independent: phase singularities. A phase per cell from
(V - V*, dV/dt), phi = atan2(-dV/dt, V - V*), or from the time-delay
embedding, phi = atan2(V(t - tau) - V*, V(t) - V*); the topological charge of each elementary loop of the
fibre layout, the parallelogram of cells (fibre i, row j), (i+1, j),
(i+1, j+1), (i, j+1) (counterclockwise in x-y), is the sum of the wrapped
phase differences around it over 2 pi. Loops of non-zero charge within a
merge distance form one tip (net charge kept, zero-sum groups dropped) at
the mean centre of the loops of the net sign. Charge -1 is a wave turning
counterclockwise (the phase grows with time, so it falls along the
direction of rotation).

Linker: tips of successive snapshots are matched by a minimum-total-
distance assignment among pairs closer than max_speed x elapsed time;
an unmatched tip starts a track; a track not matched for longer than a gap
ends.

Rotors: a rotor's tip does not always move continuously. When the wave
front meets its own refractory tail near the core, a pair of tips of
opposite charge appears there and the old tip annihilates with the new
one of opposite charge: the tip jumps by up to a millimetre within one
snapshot (seen in the full-size ER run: about once a turn, 0.5-1 mm).
The linker rightly ends the track there (the jump is no motion); chain()
joins such tracks into one rotor, so that one rotor is counted once.
"""
import math

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, cKDTree
from scipy.spatial import QhullError

TWO_PI = 2.0 * math.pi


def cell_classes(v, dv, iso, eps=0.0):
    """Method A classes 0..3 (see the module doc) as uint8. Falling means
    dV/dt < -eps (eps >= 0, in the units of dv): a resting cell drifting by
    less than eps counts as flat (with the rising ones), not as falling."""
    return ((dv >= -eps).astype(np.uint8) << 1) | (v >= iso).astype(np.uint8)


def clusters(pts, r):
    """Labels of the groups of points connected by links shorter than or
    equal to r (single linkage); pts (n, 2)."""
    n = len(pts)
    if n <= 1:
        return np.zeros(n, int), n
    p = cKDTree(pts).query_pairs(r, output_type="ndarray")
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n, n)) if len(p) else coo_matrix((n, n))
    k, lab = connected_components(g, directed=False)
    return lab, k


class ClassTips:
    """Method A on fixed cell centres x, y (um) with threshold distance r_um;
    eps: see cell_classes; tree: a cKDTree of the same centres, if built."""

    def __init__(self, x, y, r_um, eps=0.0, tree=None):
        self.eps = float(eps)
        self.pts = np.column_stack([x, y]).astype(float)
        self.r = float(r_um)
        self.tree = cKDTree(self.pts) if tree is None else tree
        p = self.tree.query_pairs(self.r, output_type="ndarray")
        self.i = p[:, 0].astype(np.int32)
        self.j = p[:, 1].astype(np.int32)

    def candidates(self, v, dv, iso):
        """Boolean mask of the candidate cells (all four classes within r) for V, dV/dt, isovalue (mV, mV/ms)."""
        c = cell_classes(v, dv, iso, self.eps)
        seen = np.left_shift(np.uint8(1), c)          # each cell sees its own class
        ci, cj = c[self.i], c[self.j]
        d = ci != cj
        ii, jj = self.i[d], self.j[d]
        np.bitwise_or.at(seen, ii, np.left_shift(np.uint8(1), cj[d]))
        np.bitwise_or.at(seen, jj, np.left_shift(np.uint8(1), ci[d]))
        return seen == 15

    def find(self, v, dv, iso):
        """Tips as an array of rows (x_um, y_um, cells)."""
        idx = np.nonzero(self.candidates(v, dv, iso))[0]
        if idx.size == 0:
            return np.zeros((0, 3))
        pts = self.pts[idx]
        lab, k = clusters(pts, self.r)
        cnt = np.bincount(lab, minlength=k)
        cx = np.bincount(lab, pts[:, 0], k) / cnt
        cy = np.bincount(lab, pts[:, 1], k) / cnt
        return np.column_stack([cx, cy, cnt])


def delay_phase(v, v_lag, vstar):
    """phi = atan2(V(t - tau) - V*, V(t) - V*): rest about -135 deg, upstroke
    about -45, plateau 45, repolarisation 135; grows with time."""
    return np.arctan2(v_lag - vstar, v - vstar)


def dvdt_phase(v, dv, vstar, scale_ms=1.0):
    """phi = atan2(-scale dV/dt, V - V*): rest 180, upstroke -90, peak 0,
    repolarisation 90 deg; grows with time like delay_phase."""
    return np.arctan2(-scale_ms * dv, v - vstar)


def wrap(a):
    """Angles to [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


class PhaseTips:
    """Method B on the (fibre, row) index grid: grid[iy, ix] = cell index."""

    def __init__(self, x, y, grid, merge_um):
        g = np.asarray(grid)
        if g.shape[0] < 2 or g.shape[1] < 2:
            raise ValueError("phase singularities need at least 2 fibres of 2 cells")
        self.a = g[:-1, :-1].ravel()     # (i, j)
        self.b = g[:-1, 1:].ravel()      # (i+1, j)
        self.c = g[1:, 1:].ravel()       # (i+1, j+1)
        self.d = g[1:, :-1].ravel()      # (i, j+1)
        self.cx = (x[self.a] + x[self.b] + x[self.c] + x[self.d]) / 4.0
        self.cy = (y[self.a] + y[self.b] + y[self.c] + y[self.d]) / 4.0
        self.merge = float(merge_um)

    def charges(self, phi):
        """Topological charge (int8) of every 2 x 2 loop of the grid for the phase phi (rad)."""
        pa, pb, pc, pd = phi[self.a], phi[self.b], phi[self.c], phi[self.d]
        s = wrap(pb - pa) + wrap(pc - pb) + wrap(pd - pc) + wrap(pa - pd)
        return np.rint(s / TWO_PI).astype(np.int8)

    def find(self, phi):
        """Tips as rows (x_um, y_um, net charge, loops)."""
        q = self.charges(phi)
        idx = np.nonzero(q)[0]
        if idx.size == 0:
            return np.zeros((0, 4))
        pts = np.column_stack([self.cx[idx], self.cy[idx]])
        lab, k = clusters(pts, self.merge)
        out = []
        for g in range(k):
            m = lab == g
            net = int(q[idx[m]].sum())
            if net == 0:
                continue
            use = m & (np.sign(q[idx]) == np.sign(net))
            out.append((pts[use, 0].mean(), pts[use, 1].mean(), net, int(m.sum())))
        return np.array(out, float).reshape(-1, 4)


def arm_angle(tree, pts, v, iso, tip, radius):
    """Direction (rad, from +x) from the tip to the excited part (V >= iso)
    of the cells within radius: the centroid of the excited cells minus the
    centroid of all the cells in the disk (so a disk cut by a border is not
    biased towards the tissue). NaN when the disk is all excited or all not."""
    idx = np.asarray(tree.query_ball_point(tip, radius), int)
    if idx.size < 3:
        return float("nan")
    ex = v[idx] >= iso
    if ex.all() or not ex.any():
        return float("nan")
    d = pts[idx[ex]].mean(axis=0) - pts[idx].mean(axis=0)
    return math.atan2(d[1], d[0])


def link(times, tips, max_speed_um_ms, gap_ms=0.0):
    """Tracks from per-snapshot tip positions.

    times: snapshot times (ms) of the searched snapshots; tips: one (k, >=2)
    array of (x, y, ...) per snapshot. A track may be extended by a tip
    within max_speed x (t - t_last) of its last point while t - t_last is at
    most one snapshot step + gap_ms; among the allowed pairs the assignment
    of least total distance wins. Returns a list of tracks, each a list of
    (snapshot index, tip index)."""
    times = np.asarray(times, float)
    step = float(np.median(np.diff(times))) if times.size > 1 else 1.0
    reach = step + gap_ms + 1e-9 * max(1.0, step)
    tracks, active = [], []          # active: indices into tracks
    for n, (t, p) in enumerate(zip(times, tips)):
        p = np.asarray(p, float).reshape(len(p), -1) if len(p) else np.zeros((0, 2))
        active = [k for k in active if t - times[tracks[k][-1][0]] <= reach]
        used = np.zeros(len(p), bool)
        if active and len(p):
            last = np.array([tips[tracks[k][-1][0]][tracks[k][-1][1]][:2] for k in active], float)
            el = np.array([t - times[tracks[k][-1][0]] for k in active])
            dist = np.hypot(last[:, None, 0] - p[None, :, 0], last[:, None, 1] - p[None, :, 1])
            allowed = dist <= (max_speed_um_ms * el)[:, None]
            if allowed.any():
                big = 1e6 * (1.0 + dist.max())
                rows, cols = linear_sum_assignment(np.where(allowed, dist, big))
                for r_, c_ in zip(rows, cols):
                    if allowed[r_, c_]:
                        tracks[active[r_]].append((n, int(c_)))
                        used[c_] = True
        for c_ in np.nonzero(~used)[0]:
            tracks.append([(n, int(c_))])
            active.append(len(tracks) - 1)
    return tracks


def chain(tracks, step_ms, gap_ms=0.0, jump_um=2000.0, early_ms=None):
    """Rotors: tracks joined across tip jumps. tracks: dicts with
    t_start_ms, t_end_ms, lifetime_ms, x_start_um, y_start_um, x_end_um,
    y_end_um and optionally charge. Track j continues track i when it
    starts at most early_ms (default one snapshot step; the pair can be
    created a few ms before the old tip annihilates) before i's last point
    or at most one step + gap_ms after it (t_end_i - early <= t_start_j <=
    t_end_i + step + gap), later than i started, within jump_um of i's last point, and, where both have
    a charge, with the same charge. Each track continues at most one track
    and is continued by at most one: tracks in order of their end take,
    among the free candidates, the longest-lived (then the nearest), since
    of a created pair the partner that annihilates lives a snapshot or two.
    jump_um <= 0: no joining. Returns lists of track indices, each in time
    order, the lists ordered by their first track's start."""
    n = len(tracks)
    nxt, prev = [-1] * n, [-1] * n
    early = step_ms if early_ms is None else max(early_ms, step_ms)
    if jump_um > 0:
        eps = 1e-9 * max(1.0, step_ms)
        for i in sorted(range(n), key=lambda k: (tracks[k]["t_end_ms"], tracks[k]["t_start_ms"])):
            a = tracks[i]
            best = None
            for j in range(n):
                b = tracks[j]
                if j == i or prev[j] >= 0 or b["t_start_ms"] <= a["t_start_ms"] + eps:
                    continue
                if not (a["t_end_ms"] - early - eps <= b["t_start_ms"] <= a["t_end_ms"] + step_ms + gap_ms + eps):
                    continue
                if "charge" in a and "charge" in b and a["charge"] != b["charge"]:
                    continue
                d = math.hypot(b["x_start_um"] - a["x_end_um"], b["y_start_um"] - a["y_end_um"])
                if d > jump_um:
                    continue
                key = (-b["lifetime_ms"], d)
                if best is None or key < best[0]:
                    best = (key, j)
            if best is not None:
                nxt[i], prev[best[1]] = best[1], i
    out = []
    for k in range(n):
        if prev[k] < 0:
            c = [k]
            while nxt[c[-1]] >= 0:
                c.append(nxt[c[-1]])
            out.append(c)
    out.sort(key=lambda c: (tracks[c[0]]["t_start_ms"], tracks[c[0]]["x_start_um"]))
    return out


def smooth(t, p, window_ms):
    """Centred moving average over window_ms (points within +-window/2 of
    each time), the window shrunk symmetrically at the ends so that a
    straight motion is not bent there."""
    t = np.asarray(t, float)
    p = np.asarray(p, float)
    if window_ms <= 0 or len(t) < 3:
        return p.copy()
    h = window_ms / 2.0
    out = np.empty_like(p)
    for k in range(len(t)):
        hh = min(h, t[k] - t[0], t[-1] - t[k])
        m = np.abs(t - t[k]) <= hh + 1e-9
        out[k] = p[m].mean(axis=0)
    return out


def hull_area(p):
    """Area of the convex hull of points (n, 2); 0 for fewer than 3 or collinear."""
    p = np.unique(np.asarray(p, float), axis=0)
    if len(p) < 3:
        return 0.0
    try:
        return float(ConvexHull(p).volume)
    except QhullError:
        return 0.0


def rotation(t, angles):
    """(period_ms, sense) from a least-squares line through the unwrapped
    arm angles; sense 'ccw' (angle grows) or 'cw'. NaN / '' with fewer than 5
    finite angles or less than half a turn."""
    t = np.asarray(t, float)
    a = np.asarray(angles, float)
    ok = np.isfinite(a)
    if ok.sum() < 5:
        return float("nan"), ""
    t, a = t[ok], np.unwrap(a[ok])
    if abs(a[-1] - a[0]) < math.pi:
        return float("nan"), ""
    slope = np.polyfit(t - t.mean(), a, 1)[0]
    return TWO_PI / abs(slope), ("ccw" if slope > 0 else "cw")


def track_stats(t, xy, smooth_ms, angles=None, charges=None):
    """Measures of one track: t (ms), xy (n, 2) in um."""
    t = np.asarray(t, float)
    xy = np.asarray(xy, float)
    life = float(t[-1] - t[0])
    s = smooth(t, xy, smooth_ms)
    path = float(np.hypot(*np.diff(s, axis=0).T).sum()) if len(t) > 1 else 0.0
    raw_path = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(t) > 1 else 0.0
    out = {"t_start_ms": float(t[0]), "t_end_ms": float(t[-1]), "lifetime_ms": life, "points": int(len(t)),
           "x_start_um": float(xy[0, 0]), "y_start_um": float(xy[0, 1]),
           "x_end_um": float(xy[-1, 0]), "y_end_um": float(xy[-1, 1]),
           "x_mean_um": float(xy[:, 0].mean()), "y_mean_um": float(xy[:, 1].mean()),
           "drift_x_um": float(xy[-1, 0] - xy[0, 0]), "drift_y_um": float(xy[-1, 1] - xy[0, 1]),
           "path_um": path,
           # um/ms = mm/s; /1000 -> m/s
           "mean_speed_m_s": path / life / 1000.0 if life > 0 else float("nan"),
           "raw_speed_m_s": raw_path / life / 1000.0 if life > 0 else float("nan"),
           "meander_area_mm2": hull_area(s) / 1e6,
           "raw_meander_area_mm2": hull_area(xy) / 1e6}
    if angles is not None:
        out["period_ms"], out["rotation"] = rotation(t, angles)
    if charges is not None and len(charges):
        out["charge"] = int(np.sign(np.sum(charges)))
    return out
