#!/usr/bin/env python3
"""Key floors: fewer keys than these, no re-keying of a channel can have and stay within the
tolerance of the input's playback. Issue #13's benchmark measures every tool against them, and
checks that every output `verify --against` certifies within has at least as many keys.

    python3 bench/floor.py INPUT.glb TOLERANCE          # per channel, as JSON
    python3 bench/floor.py --joint INPUT.glb TOLERANCE  # per node, both channels sharing T

The argument, per channel of a node (the README restates it, under the benchmarks). Where an
output channel has no key strictly inside a window of time, it is one piece there:
- LINEAR translation: a straight line, so its second difference over three equally spaced
  times `t - r, t, t + r` is zero;
- CUBICSPLINE translation: a cubic polynomial, so its fourth difference over five equally
  spaced times is zero;
- LINEAR rotation (slerp): a one-parameter subgroup `q(t) = q0 exp(t w)`, so the rotation from
  `t - r` to `t` is the one from `t` to `t + r`.
An output whose error is at most `e` at each of those times has input differences of at most
`4e` (line), `16e` (cubic) and, for rotations within an angle `a` of the input's, an angle at
most `4a` between the two rotations (the angle between rotations is a metric invariant on both
sides, so the errors add up). Where the input's own difference is larger, the output needs a
key strictly inside the window; the fewest points that fall inside every such window is the
channel's floor (found exactly, greedily by the windows' right ends).

What bounds the error `e` and the angle `a`: every vertex the node moves (its mesh's and those
of its descendants that no channel of the animation moves; every entry of their POSITION
accessors, as `verify`'s boxes take them, referenced by the indices or not) is within the
tolerance `T` of the input's, in world space. So, with `s` the smallest stretch of the node's parent's world
transform (a parent that no channel moves; nodes with a moving ancestor or a moving scale get
no floor here):
- the node's origin is within `T / s + 2 d` of the input's, where `d` is the distance from the
  origin to the vertices' convex hull (a point of the hull is within `T / s`, and a rotation
  moves it at most `2 d` from where it moves the origin);
- two vertices `y, y'` are each within `T / s`, so `|(E - I)(y - y')| <= 2 T / s` for the
  rotation error `E`; with `E` of angle `b` about the axis `u`, that is
  `2 sin(b / 2) |u x (y - y')|`, so `b <= 2 asin(T / (s rho))`, `rho` the least, over axes, of
  the largest `|u x (y - y')|` (found by branch and bound, with the bound's own slack).
The floor holds for any output that animates the same channels of the same nodes, played by the
glTF rules; it says nothing of channels it gives no floor (counted as 0), nor of animations
with a channel that names no node (`KHR_animation_pointer`), which get none.
"""
import bisect
import json
import math
import struct
import sys

# ---- reading the file -------------------------------------------------------------------------

COMP = {5120: ("b", 1, 127.0), 5121: ("B", 1, 255.0), 5122: ("h", 2, 32767.0),
        5123: ("H", 2, 65535.0), 5125: ("I", 4, None), 5126: ("f", 4, None)}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def load(path):
    data = open(path, "rb").read()
    if data[:4] != b"glTF":
        raise ValueError(f"{path}: floors are computed for GLB files")
    n = struct.unpack("<I", data[12:16])[0]
    doc = json.loads(data[20:20 + n])
    rest = data[20 + n:]
    binary = rest[8:8 + struct.unpack("<I", rest[:4])[0]] if len(rest) >= 8 else b""
    return doc, binary


def accessor(doc, binary, index):
    """The accessor's elements as tuples of floats (normalized integers decoded), or None for
    what this reader does not decode (sparse, compressed or external buffers)."""
    a = doc["accessors"][index]
    if "sparse" in a or "bufferView" not in a:
        return None
    view = doc["bufferViews"][a["bufferView"]]
    if view.get("buffer", 0) != 0 or "extensions" in view:
        return None
    fmt, size, scale = COMP[a["componentType"]]
    width = WIDTH[a["type"]]
    stride = view.get("byteStride") or size * width
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    out = []
    for i in range(a["count"]):
        v = struct.unpack_from(f"<{width}{fmt}", binary, start + i * stride)
        if a.get("normalized") and scale:
            v = tuple(max(x / scale, -1.0) for x in v)
        out.append(tuple(float(x) for x in v))
    return out


# ---- small linear algebra ---------------------------------------------------------------------

def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def qconj(q):
    return (-q[0], -q[1], -q[2], q[3])


def qnorm(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def qangle(q):
    """The rotation angle of a unit quaternion, in [0, pi]."""
    v = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2])
    return 2.0 * math.atan2(v, abs(q[3]))


def qmat(q):
    x, y, z, w = qnorm(q)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))]
            for i in range(len(a))]


def local_matrix(node):
    """The node's rest transform as a 4x4 (row-major) matrix."""
    if "matrix" in node:
        m = node["matrix"]  # column-major
        return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
    t = node.get("translation", [0, 0, 0])
    r = qmat(node.get("rotation", [0, 0, 0, 1]))
    s = node.get("scale", [1, 1, 1])
    return [[r[i][0] * s[0], r[i][1] * s[1], r[i][2] * s[2], t[i]] for i in range(3)] + [[0, 0, 0, 1]]


def apply(m, p):
    return tuple(m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3] for i in range(3))


def least_stretch(m):
    """The smallest singular value of the 3x3 part of `m` (Jacobi on its Gram matrix)."""
    a = [[sum(m[k][i] * m[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    for _ in range(50):
        off = max(abs(a[0][1]), abs(a[0][2]), abs(a[1][2]))
        if off < 1e-15 * max(1.0, max(abs(a[i][i]) for i in range(3))):
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            if a[p][q] == 0:
                continue
            theta = (a[q][q] - a[p][p]) / (2 * a[p][q])
            t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1))
            c = 1 / math.sqrt(t * t + 1)
            s = t * c
            for k in range(3):
                akp, akq = a[k][p], a[k][q]
                a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
            for k in range(3):
                apk, aqk = a[p][k], a[q][k]
                a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
    return math.sqrt(max(min(a[i][i] for i in range(3)), 0.0))


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def norm(v):
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


# ---- what bounds the errors: the hull of the vertices -----------------------------------------

def hull_distance(points, iterations=2000):
    """An upper bound on the distance from the origin to the convex hull of `points`: the
    length of a point of the hull (Frank-Wolfe with away steps, over convex weights)."""
    if not points:
        return math.inf
    weights = {0: 1.0}
    x = points[0]
    for _ in range(iterations):
        if norm(x) < 1e-12:
            break
        # Toward the point farthest along -x, or away from the held point farthest along x.
        i = min(range(len(points)), key=lambda k: dot(points[k], x))
        j = max(weights, key=lambda k: dot(points[k], x))
        gap_to = dot(x, x) - dot(points[i], x)
        gap_away = dot(points[j], x) - dot(x, x)
        if gap_to <= 1e-15 and gap_away <= 1e-15:
            break
        if gap_to >= gap_away:
            d = sub(points[i], x)
            limit = 1.0
        else:
            d = sub(x, points[j])
            wj = weights[j]
            limit = wj / (1.0 - wj) if wj < 1.0 else math.inf
        dd = dot(d, d)
        if dd == 0:
            break
        step = min(max(-dot(x, d) / dd, 0.0), limit)
        if gap_to >= gap_away:
            for k in weights:
                weights[k] *= 1 - step
            weights[i] = weights.get(i, 0.0) + step
        else:
            for k in weights:
                weights[k] *= 1 + step
            weights[j] -= step
            if weights[j] <= 1e-15:
                del weights[j]
        total = sum(weights.values())
        x = tuple(sum(w * points[k][c] for k, w in weights.items()) / total for c in range(3))
    return norm(x)


def extremes(points, count=48):
    """A few of `points` that are extreme along spread directions (their hull is inside the
    whole hull, so what they bound holds a fortiori)."""
    out = set()
    golden = math.pi * (3 - math.sqrt(5))
    for k in range(count):
        z = 1 - 2 * (k + 0.5) / count
        r = math.sqrt(1 - z * z)
        d = (r * math.cos(golden * k), r * math.sin(golden * k), z)
        out.add(max(range(len(points)), key=lambda i: dot(points[i], d)))
    return [points[i] for i in sorted(out)]


def least_spread(points):
    """A lower bound on rho = min over unit axes u of max over pairs |u x (p - q)|: branch and
    bound over the faces of the cube, projected onto the sphere (which shortens distances), the
    function being D-Lipschitz in u (D the largest |p - q|)."""
    pairs = [sub(p, q) for i, p in enumerate(points) for q in points[i + 1:]]
    if not pairs:
        return 0.0
    big = max(norm(u) for u in pairs)

    def spread(axis):
        a = axis
        n = norm(a)
        a = (a[0] / n, a[1] / n, a[2] / n)
        return max(norm(cross(a, u)) for u in pairs)

    def face_point(face, s, t):
        axis, sign = divmod(face, 2)
        p = [0.0, 0.0, 0.0]
        p[axis] = 1.0 if sign else -1.0
        p[(axis + 1) % 3] = s
        p[(axis + 2) % 3] = t
        return tuple(p)

    # Cells (face, centre s, centre t, half side): every axis is within sqrt(2) * half of a
    # cell's centre on the cube, and so on the sphere.
    cells = [(f, (i + 0.5) / 4 * 2 - 1, (j + 0.5) / 4 * 2 - 1, 0.25)
             for f in range(6) for i in range(4) for j in range(4)]
    best = math.inf
    # The least bound of the cells left out: the minimum is at least the least of it and of
    # the bounds of the cells still in play.
    dropped = math.inf
    for _ in range(12):
        scored = []
        for f, s, t, h in cells:
            v = spread(face_point(f, s, t))
            best = min(best, v)
            scored.append((v - big * math.sqrt(2) * h, (f, s, t, h)))
        lower = min(x for x, _ in scored)
        if min(lower, dropped) >= 0.99 * best:
            return max(min(lower, dropped), 0.0)
        dropped = min([dropped] + [x for x, _ in scored if x >= 0.99 * best])
        cells = [(f, s + ds * h / 2, t + dt * h / 2, h / 2) for x, (f, s, t, h) in scored
                 if x < 0.99 * best for ds in (-1, 1) for dt in (-1, 1)]
        if len(cells) > 20000:
            break
    return max(min([dropped] + [spread(face_point(f, s, t)) - big * math.sqrt(2) * h
                                for f, s, t, h in cells]), 0.0)


# ---- the input's playback ---------------------------------------------------------------------

class Track:
    """A LINEAR channel's playback by the glTF rules (lerp; slerp of the normalized keys on the
    short arc)."""

    def __init__(self, times, values, rotation):
        # Rotation keys normalized before they are slerped, as the glTF rules play them (keys
        # stored as normalized integers are off unit length).
        self.times, self.rotation = times, rotation
        self.values = [qnorm(v) for v in values] if rotation else values

    def at(self, t):
        ts = self.times
        if t <= ts[0]:
            return self.values[0]
        if t >= ts[-1]:
            return self.values[-1]
        i = bisect.bisect_right(ts, t) - 1
        u = (t - ts[i]) / (ts[i + 1] - ts[i])
        a, b = self.values[i], self.values[i + 1]
        if not self.rotation:
            return tuple(x + (y - x) * u for x, y in zip(a, b))
        d = sum(x * y for x, y in zip(a, b))
        if d < 0:
            b, d = tuple(-y for y in b), -d
        if d > 1 - 1e-12:
            return qnorm(tuple(x + (y - x) * u for x, y in zip(a, b)))
        w = math.acos(min(d, 1.0))
        sa, sb = math.sin((1 - u) * w) / math.sin(w), math.sin(u * w) / math.sin(w)
        return qnorm(tuple(sa * x + sb * y for x, y in zip(a, b)))


# ---- the windows and their stabbing -----------------------------------------------------------

def least_radius(test, near, r_max, start):
    """A radius r in (0, r_max] where `test(r)` holds, near the least: None if none of the
    radii tried passes (any radius that passes gives a valid window, the least the narrowest).
    The differences are not monotone in r: across a corner of the input (radii up to `near`,
    where the input is one piece on either side of the centre) they grow with r, and past it
    they follow the input's smooth shape, so both ranges are searched, the corner's first."""
    def bisect_down(lo, hi):
        for _ in range(10):
            mid = 0.5 * (lo + hi)
            if test(mid):
                hi = mid
            else:
                lo = mid
        return hi

    if near > 0 and test(near):
        return bisect_down(0.0, near)
    r = min(max(start, near * 1.25, 1e-9), r_max)
    if test(r):
        lo, hi = near, r
        while r / 1.25 > near:
            if not test(r / 1.25):
                lo = r / 1.25
                break
            r /= 1.25
            hi = r
        return bisect_down(lo, hi)
    while True:
        lo = r
        r *= 1.25
        if r > r_max:
            return None
        if test(r):
            return bisect_down(lo, r)


def stab(windows):
    """The fewest points inside every open window (a, b): greedily, by right end, each point
    taken just below its window's right end (so inside every window that starts before it)."""
    count, last = 0, -math.inf
    for a, b in sorted(windows, key=lambda w: w[1]):
        if a < last:
            continue
        last = b
        count += 1
    return count


def channel_floor(track, test_of, order, apart):
    """At least 2 where two of the input's values are `apart` (a constant cannot be within the
    error of both), else 0 (a channel that a constant fits may go); and at least the stabbing
    number of the windows (below)."""
    least = 2 if any(apart(a, b) for a, b in zip(track.values, track.values[1:])) or \
        apart(track.values[0], track.values[-1]) else 0
    return max(least, windows_floor(track, test_of, order))


def windows_floor(track, test_of, order):
    """Windows centred on the input's key times (and the middles between them), each with the
    least radius found where `test_of(t)(r)` holds; their stabbing number. `order` is 3 (line,
    slerp: windows (t - r, t + r)) or 5 (cubic: (t - 2r, t + 2r))."""
    ts = track.times
    if len(ts) < 3:
        return 0
    span = ts[-1] - ts[0]
    gaps = [b - a for a, b in zip(ts, ts[1:])]
    reach = 1 if order == 3 else 2
    windows = []
    start = min(gaps)
    keys = set(ts[1:-1])
    centres = sorted(keys | {0.5 * (a + b) for a, b in zip(ts, ts[1:])})
    for c in centres:
        room = min(c - ts[0], ts[-1] - c) / reach
        if room <= 0:
            continue
        # Up to `near`, the window holds no key of the input but the centre.
        i = bisect.bisect_left(ts, c)
        near = min(c - ts[i - 1], ts[i + 1] - c) / reach if c in keys else 0.0
        r = least_radius(test_of(c), min(near, room), min(room, span), start)
        if r is not None:
            windows.append((c - reach * r, c + reach * r))
            start = r
    return stab(windows)


def floors(path, tolerance, shares=None, cache=None):
    """Per animation and channel with a floor: (animation, node, path) -> {"linear": keys,
    "cubic": keys} (rotations: LINEAR only). `shares` maps a path to the fraction of the
    tolerance its channel is given (1 where absent: the whole of it); `cache` keeps the hulls'
    distances and spreads, which do not depend on the tolerance, from one call to the next."""
    shares = shares or {}
    doc, binary = load(path)
    nodes = doc.get("nodes", [])
    parent = {}
    for i, n in enumerate(nodes):
        for c in n.get("children", []):
            parent[c] = i
    out = {}
    cache = {} if cache is None else cache
    for ai, anim in enumerate(doc.get("animations", [])):
        name = anim.get("name", f"animations[{ai}]")
        moved = {}
        for ch in anim["channels"]:
            tgt = ch.get("target", {})
            if "node" in tgt:
                moved.setdefault(tgt["node"], {})[tgt.get("path")] = anim["samplers"][ch["sampler"]]
        # A channel without a node (KHR_animation_pointer) may move anything: no floors.
        if any("node" not in ch.get("target", {}) for ch in anim["channels"]):
            continue
        for n, paths in moved.items():
            if "scale" in paths or not ({"translation", "rotation"} & set(paths)):
                continue
            # The parent's world transform, which no channel of the animation may move.
            chain, p, still = [], parent.get(n), True
            while p is not None:
                if p in moved:
                    still = False
                    break
                chain.append(p)
                p = parent.get(p)
            if not still:
                continue
            world = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
            for p in reversed(chain):
                world = matmul(world, local_matrix(nodes[p]))
            stretch = least_stretch(world)
            if stretch <= 0:
                continue
            scale = nodes[n].get("scale", [1, 1, 1]) if "matrix" not in nodes[n] else None
            if scale is None:
                continue
            key = (n, ai)
            points = vertices_below(doc, binary, nodes, n, moved, scale)
            if not points:
                continue
            for pth, sampler in paths.items():
                if pth not in ("translation", "rotation") or sampler.get("interpolation", "LINEAR") != "LINEAR":
                    continue
                tl = shares.get(pth, 1.0) * tolerance / stretch
                times = [t[0] for t in accessor(doc, binary, sampler["input"]) or []]
                values = accessor(doc, binary, sampler["output"])
                if not times or values is None or len(values) != len(times):
                    continue
                if any(b <= a for a, b in zip(times, times[1:])):
                    continue
                track = Track(times, values, pth == "rotation")
                if pth == "translation":
                    if key not in cache:
                        cache[key] = hull_distance(points)
                    e = tl + 2 * cache[key]

                    def second(c, e=e, track=track):
                        def test(r):
                            a, m, b = track.at(c - r), track.at(c), track.at(c + r)
                            return norm(tuple(x - 2 * y + z for x, y, z in zip(a, m, b))) > 4 * e
                        return test

                    def fourth(c, e=e, track=track):
                        def test(r):
                            v = [track.at(c + k * r) for k in (-2, -1, 0, 1, 2)]
                            d = tuple(v[0][i] - 4 * v[1][i] + 6 * v[2][i] - 4 * v[3][i] + v[4][i]
                                      for i in range(3))
                            return norm(d) > 16 * e
                        return test

                    def apart(a, b, e=e):
                        return norm(sub(a, b)) > 2 * e

                    out[(name, n, pth)] = {"linear": channel_floor(track, second, 3, apart),
                                           "cubic": channel_floor(track, fourth, 5, apart)}
                else:
                    rkey = ("rho", key)
                    if rkey not in cache:
                        cache[rkey] = least_spread(extremes(points))
                    rho = cache[rkey]
                    if rho <= tl:
                        continue
                    angle = 2 * math.asin(tl / rho)

                    def turn(c, track=track, angle=angle):
                        def test(r):
                            a, m, b = track.at(c - r), track.at(c), track.at(c + r)
                            first = qmul(qconj(a), m)
                            then = qmul(qconj(m), b)
                            return qangle(qmul(qconj(first), then)) > 4 * angle
                        return test

                    def apart(a, b, angle=angle):
                        return qangle(qmul(qconj(a), b)) > 2 * angle

                    out[(name, n, pth)] = {"linear": channel_floor(track, turn, 3, apart)}
    return out


SPLITS = [k / 10 for k in range(1, 10)]


def joint_floors(path, tolerance):
    """Per node whose translation and rotation both move (LINEAR): the floors of the two
    channels each given the whole tolerance (`alone`, the per-channel floors above), and the
    `joint` floor: the fewest keys, over splits `f` of the tolerance in [0.1, 0.9], of a
    translation within `f T` plus a rotation within `(1 - f) T` (each channel's floor at its
    share). A vertex's deviation is at most the translation's error plus what the rotation's
    error moves it, so every output that keeps its channels within such a split is within T:
    that is how an output re-keys both channels of a node at once, and the joint floor is its
    limit (an output may also trade the shares over time; the joint floor does not bound that
    one). The ratio `joint / alone` says how far the per-channel floor is from reachable."""
    cache = {}
    alone = floors(path, tolerance, cache=cache)
    split = {f: floors(path, tolerance, {"translation": f, "rotation": 1 - f}, cache)
             for f in SPLITS}
    out = []
    for (a, n, p), v in sorted(alone.items()):
        if p != "translation" or (a, n, "rotation") not in alone:
            continue
        both = v["linear"] + alone[(a, n, "rotation")]["linear"]
        best = min(((s[(a, n, "translation")]["linear"] + s[(a, n, "rotation")]["linear"], f)
                    for f, s in split.items()
                    if (a, n, "translation") in s and (a, n, "rotation") in s), default=None)
        if best is None:
            continue
        out.append({"animation": a, "node": n, "alone": both, "joint": best[0],
                    "translation_share": best[1],
                    "ratio": round(best[0] / both, 3) if both else None})
    total_alone = sum(r["alone"] for r in out)
    total_joint = sum(r["joint"] for r in out)
    return {"nodes": out, "alone": total_alone, "joint": total_joint}


def vertices_below(doc, binary, nodes, n, moved, scale):
    """The vertices that node `n` draws, in its frame with its own (static) scale: its mesh's
    and those of descendants that no channel moves; meshes with skins or morph targets left out."""
    pts = []
    stack = [(n, [[scale[0], 0, 0, 0], [0, scale[1], 0, 0], [0, 0, scale[2], 0], [0, 0, 0, 1]])]
    while stack:
        k, m = stack.pop()
        node = nodes[k]
        if "mesh" in node and "skin" not in node and "extensions" not in node:
            for prim in doc["meshes"][node["mesh"]]["primitives"]:
                if "targets" in prim or "POSITION" not in prim.get("attributes", {}) or "extensions" in prim:
                    continue
                vs = accessor(doc, binary, prim["attributes"]["POSITION"])
                if vs is not None:
                    pts += [apply(m, v) for v in set(vs)]
        for c in node.get("children", []):
            if c not in moved:
                stack.append((c, matmul(m, local_matrix(nodes[c]))))
    return pts


def write_glb(path, times, translations, rotations, bytes_=False):
    """A one-node file: a triangle around the origin, LINEAR translation and rotation keys (the
    rotations as floats, or with `bytes_` as the normalized signed bytes they are given in)."""
    tri = [(-1.0, -1.0, 0.0), (2.0, -1.0, 0.0), (-1.0, 2.0, 0.0)]
    parts, accessors, views = [], [], []
    for values, kind in ((tri, "VEC3"), ([(t,) for t in times], "SCALAR"), (translations, "VEC3"),
                         (rotations, "VEC4")):
        small = bytes_ and kind == "VEC4"
        raw = b"".join(struct.pack(f"<{len(v)}{'b' if small else 'f'}", *v) for v in values)
        views.append({"buffer": 0, "byteOffset": sum(len(x) for x in parts), "byteLength": len(raw)})
        a = {"bufferView": len(views) - 1, "componentType": 5120 if small else 5126,
             "count": len(values), "type": kind}
        if small:
            a["normalized"] = True
        if kind != "VEC4":
            a["min"] = [min(v[k] for v in values) for k in range(len(values[0]))]
            a["max"] = [max(v[k] for v in values) for k in range(len(values[0]))]
        accessors.append(a)
        parts.append(raw)
    binary = b"".join(parts)
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
           "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(binary)}],
           "animations": [{"name": "a", "samplers": [{"input": 1, "output": 2}, {"input": 1, "output": 3}],
                           "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}},
                                        {"sampler": 1, "target": {"node": 0, "path": "rotation"}}]}]}
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    with open(path, "wb") as f:
        f.write(b"glTF" + struct.pack("<II", 2, 28 + len(text) + len(binary)) + struct.pack("<I", len(text))
                + b"JSON" + text + struct.pack("<I", len(binary)) + b"BIN\0" + binary)


def self_test(directory):
    """Floors known by construction. A translation that zigzags 10 tolerances either side of a
    line at every key: each of its corners needs a key of its own (LINEAR and CUBICSPLINE); one
    along a straight line at a steady speed: only its two ends; one that stays: none. A rotation
    about one axis whose speed flips at every key by far more than the errors allow: a key at
    each corner; one at a steady speed: two, also where its keys are stored as bytes."""
    import os
    n, tol = 21, 1e-3
    times = [i / 10 for i in range(n)]
    still = [(0.0, 0.0, 0.0, 1.0)] * n
    zig = [(0.1 * i + (10 * tol if i % 2 else -10 * tol), 0.0, 0.0) for i in range(n)]
    turns = [(0.0, 0.0, math.sin(a / 2), math.cos(a / 2)) for a in
             (0.3 * i + (0.05 if i % 2 else -0.05) for i in range(n))]
    line = [(0.1 * i, 0.05 * i, 0.0) for i in range(n)]
    steady = [(0.0, 0.0, math.sin(0.15 * i), math.cos(0.15 * i)) for i in range(n)]
    # A steady turn about z given as normalized signed bytes, off unit length by up to 0.4%:
    # normalized (as the glTF rules play them) they are one turn at a steady speed (each key's
    # time is its angle), so two keys do (slerped as they are stored, they would not).
    byte_keys = [(0, 0, s, c) for s, c in ((0, 127), (20, 125), (40, 121), (60, 112), (80, 98), (100, 78))]
    byte_times = [math.atan2(s, c) for _, _, s, c in byte_keys]
    path = os.path.join(directory, "floor_self_test.glb")
    for times_, translations, rotations, small, tol_, want in (
            (times, zig, turns, False, tol, (n - 2, n - 2, n - 2)),
            (times, line, steady, False, tol, (2, 2, 2)),
            (byte_times, [(0.0, 0.0, 0.0)] * len(byte_keys), byte_keys, True, 1e-5, (0, 0, 2))):
        write_glb(path, times_, translations, rotations, small)
        got = floors(path, tol_)
        have = (got[("a", 0, "translation")]["linear"], got[("a", 0, "translation")]["cubic"],
                got[("a", 0, "rotation")]["linear"])
        if have != want:
            raise SystemExit(f"bench/floor.py: self-test: floors {have}, by construction {want}")
    os.remove(path)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--self-test"]:
        self_test(sys.argv[2] if len(sys.argv) > 2 else ".")
        print("bench/floor.py: self-test passed")
        sys.exit(0)
    if sys.argv[1:2] == ["--joint"]:
        print(json.dumps(joint_floors(sys.argv[2], float(sys.argv[3])), indent=1))
        sys.exit(0)
    result = floors(sys.argv[1], float(sys.argv[2]))
    print(json.dumps([{"animation": a, "node": n, "path": p, **v} for (a, n, p), v in sorted(result.items())],
                     indent=1))
