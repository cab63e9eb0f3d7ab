"""The float64 numpy twin of the LSAO pass: exactly the algorithm of glsl/core (same surface
slopes, same lines, same stack rules, same gather and reconstruction), for small images: the
independent check of the shaders. Where the shader has a cheaper equivalent (a polyline
vertex's slice coordinates from dot products) this file derives the same quantity another way
(from its cosine and distance). It sweeps every line whole, all lines in lockstep: the shader's
segments (``segment_length``, lsao_gl.segments) resume from stored stacks and compute the same
values, so the twin checks them as they are.

    V = reference_obscurance(view_z, projection, settings, normals=None)

``view_z`` is view-space z per input texel (guard band included), NaN for sky, rows in GL
order (row 0 = bottom). The result has the output size (input minus the guard band).
"""
from __future__ import annotations

import numpy as np

from ..constants import (BLOCK_MERGE_WEIGHT, FIX_ONE, FIXED_TANGENT, GAUSS_NODE, GRAZING_SLOPE, MERGE_ALONE, MERGE_KERNELS,
                         MERGE_NORMAL_HI, MERGE_NORMAL_LO, MERGE_PLANE_TOLERANCE, PLANE_CONTINUITY, SKY_LIMIT,
                         STRAIGHT_SINE)
from ..layout import fixed_minor, orientations, sub_size
from ..projection import Projection
from ..settings import Settings


def falloff(dist: np.ndarray, settings: Settings) -> np.ndarray:
    r2 = settings.radius ** 2
    if settings.falloff == "quadratic":
        return np.maximum(0.0, 1.0 - dist * dist / r2)
    return r2 / (r2 + dist * dist)


def toward_eye(p: np.ndarray, projection: Projection) -> np.ndarray:
    if not projection.perspective:
        return np.broadcast_to(np.array([0.0, 0.0, 1.0]), p.shape).copy()
    length = np.linalg.norm(p, axis=-1, keepdims=True)
    return np.where(length > 0, -p / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])


def pop_tangent(settings: Settings) -> float:
    return FIXED_TANGENT if settings.estimator == "paper" else -1.0


def occluder(o: np.ndarray, p: np.ndarray, e: np.ndarray, settings: Settings):
    """(elevation cos(v, e), pop weight, distance) of occluders o for receivers p; see
    glsl/core/sweep.comp."""
    v = o - p
    dist = np.linalg.norm(v, axis=-1)
    valid = dist > 1e-7 * (1.0 + np.linalg.norm(p, axis=-1))
    c = np.where(valid, np.sum(v * e, axis=-1) / np.where(valid, dist, 1.0), -1.0)
    w = np.where(valid, np.maximum(0.0, c - pop_tangent(settings)) * falloff(dist, settings), 0.0)
    return c, w, np.where(valid, dist, 0.0)


def density(c, cg, cosine: bool):
    """The slice measure per unit cosine (see glsl/core/sweep.comp); cg = (cos, sin) of gamma."""
    if not cosine:
        return np.ones_like(c)
    return c * cg[0] + np.sqrt(np.maximum(0.0, 1.0 - c * c)) * cg[1]


def measure_to(c, cg, cosine: bool):
    """Antiderivative of :func:`density` over the cosine."""
    if not cosine:
        return c
    s = np.sqrt(np.maximum(0.0, 1.0 - c * c))
    return 0.5 * cg[0] * c * c + 0.5 * cg[1] * (c * s - np.arccos(np.clip(c, -1.0, 1.0)))


def piece_occlusion(a, b, lo, hi, cg, settings, cosine: bool):
    """Falloff-weighted measure of the directions lo..hi toward the straight pieces from
    vertices a to b, each (cosine, distance) from the receiver: two-point Gauss."""
    ax, ay = a[1] * np.sqrt(np.maximum(0.0, 1.0 - a[0] ** 2)), a[1] * a[0]
    mx, my = b[1] * np.sqrt(np.maximum(0.0, 1.0 - b[0] ** 2)) - ax, b[1] * b[0] - ay
    area = ax * my - ay * mx
    half = 0.5 * (hi - lo)
    total = 0.0
    for node in (-GAUSS_NODE, GAUSS_NODE):
        c = 0.5 * (hi + lo) + half * node
        cross = np.sqrt(np.maximum(0.0, 1.0 - c * c)) * my - c * mx
        t = np.minimum(np.abs(area) / np.maximum(np.abs(cross), 1e-30), 1e4 * settings.radius)
        total = total + falloff(t, settings) * density(c, cg, cosine)
    return total * half


def moments_to(c, cg):
    """Antiderivatives of c * density and s * density (cosine estimator): the bent normal's
    moments along e and along the side direction w."""
    s3 = np.maximum(0.0, 1.0 - c * c) ** 1.5
    return (cg[0] * c ** 3 - cg[1] * s3) / 3.0, (cg[1] * (3.0 * c - c ** 3) - cg[0] * s3) / 3.0


def piece_moments(a, b, lo, hi, cg, settings):
    """:func:`piece_occlusion`'s nodes and hits weighted by the direction (c, s)."""
    ax, ay = a[1] * np.sqrt(np.maximum(0.0, 1.0 - a[0] ** 2)), a[1] * a[0]
    mx, my = b[1] * np.sqrt(np.maximum(0.0, 1.0 - b[0] ** 2)) - ax, b[1] * b[0] - ay
    area = ax * my - ay * mx
    half = 0.5 * (hi - lo)
    me = mw = 0.0
    for node in (-GAUSS_NODE, GAUSS_NODE):
        c = 0.5 * (hi + lo) + half * node
        s = np.sqrt(np.maximum(0.0, 1.0 - c * c))
        t = np.minimum(np.abs(area) / np.maximum(np.abs(s * my - c * mx), 1e-30), 1e4 * settings.radius)
        f = falloff(t, settings) * density(c, cg, True)
        me, mw = me + f * c, mw + f * s
    return me * half, mw * half


def slab_thickness(q, projection, settings):
    """The thickness prior's slab at points q: absolute, or a fraction of the distance along
    the view ray (orthographic: of the depth)."""
    if settings.thickness_mode == "relative":
        along = np.linalg.norm(q, axis=-1) if projection.perspective else -q[..., 2]
        return settings.thickness * along
    return np.full(q.shape[:-1], settings.thickness)


def reconstruct_normals(view_z: np.ndarray, projection: Projection) -> np.ndarray:
    """glsl/core/normals.comp: the cross product of the smaller one-sided differences."""
    h, w = view_z.shape
    ty, tx = np.mgrid[0:h, 0:w]
    p = projection.view_position(tx, ty, np.nan_to_num(view_z), (w, h))
    sky = np.isnan(view_z)
    pad = np.full((h + 2, w + 2, 3), np.nan)
    pad[1:-1, 1:-1] = np.where(sky[..., None], np.nan, p)

    def smaller(minus, plus):
        a, b = p - minus, plus - p
        a_ok, b_ok = ~np.isnan(a[..., 0]), ~np.isnan(b[..., 0])
        pick_a = a_ok & (~b_ok | (np.abs(np.nan_to_num(a[..., 2])) <= np.abs(np.nan_to_num(b[..., 2]))))
        out = np.where(pick_a[..., None], a, np.where(b_ok[..., None], b, 0.0))
        return np.nan_to_num(out)

    dx = smaller(pad[1:-1, :-2], pad[1:-1, 2:])
    dy = smaller(pad[:-2, 1:-1], pad[2:, 1:-1])
    c = np.cross(dx, dy)
    length = np.linalg.norm(c, axis=-1, keepdims=True)
    e = toward_eye(p.reshape(-1, 3), projection).reshape(p.shape)
    n = np.where(length > 0, c / np.where(length > 0, length, 1.0), e)
    n = np.where((np.sum(n * e, axis=-1) < 0)[..., None], -n, n)
    return np.where(sky[..., None], [0.0, 0.0, 1.0], n)


def slice_normal(texels, centres, p, e, side, normals, projection, input_size):
    """(a, b, hidden): the receiver normal's components along e and along the side direction,
    and whether it faces away from the viewer (a back face: it receives no occlusion)."""
    x, y = texels
    n = normals[y, x].astype(np.float64)
    q = projection.view_position(centres[0] + side[0], centres[1] + side[1], p[:, 2], input_size) - p
    d = q - e * np.sum(q * e, axis=-1, keepdims=True)
    dl = np.linalg.norm(d, axis=-1)
    nl = np.linalg.norm(n, axis=-1)
    ok = (dl > 0) & (nl > 0)
    d = d / np.where(dl > 0, dl, 1.0)[:, None]
    nl_safe = np.where(nl > 0, nl, 1.0)
    facing = np.sum(n * e, axis=-1)
    a = np.maximum(facing / nl_safe, 1e-3)
    b = np.sum(n * d, axis=-1) / nl_safe
    return np.where(ok, a, 1.0), np.where(ok, b, 0.0), facing < 0


def _affine(z, projection):
    with np.errstate(divide="ignore", invalid="ignore"):
        return 1.0 / z if projection.perspective else z


def _plane(a0, a1, a2):
    d1, d2 = a1 - a0, a2 - a1
    return np.abs(d2 - d1) <= PLANE_CONTINUITY * np.maximum(np.abs(d1), np.abs(d2))


def surface_slopes(view_z: np.ndarray, projection: Projection, settings: Settings) -> np.ndarray:
    """glsl/core/slopes.comp: (H, W, 4) change of affine depth per texel toward -x, +x, -y, +y
    along each texel's own surface (0 for sky)."""
    h, w = view_z.shape
    pad = np.full((h + 4, w + 4), np.nan)
    pad[2:-2, 2:-2] = view_z
    z = view_z
    a = _affine(z, projection)
    out = np.zeros((h, w, 4))
    for i, (dx, dy) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        def at(k):
            return pad[2 + k * dy:2 + k * dy + h, 2 + k * dx:2 + k * dx + w]
        z_out, z_in, z_out2, z_in2 = at(1), at(-1), at(2), at(-2)
        ok_out, ok_in, ok_out2, ok_in2 = (~np.isnan(v) for v in (z_out, z_in, z_out2, z_in2))
        a_out, a_in, a_out2, a_in2 = (_affine(v, projection) for v in (z_out, z_in, z_out2, z_in2))
        with np.errstate(invalid="ignore", divide="ignore"):
            same_out = ok_out & (np.abs(1.0 - z_out / z) < settings.depth_tolerance)
            same_in = ok_in & (np.abs(1.0 - z_in / z) < settings.depth_tolerance)
            toward = ok_out & ((ok_in & _plane(a_in, a, a_out)) | (ok_out2 & _plane(a, a_out, a_out2)))
            back = ok_in & ok_in2 & _plane(a_in2, a_in, a)
            slope = np.where(same_out | toward, a_out - a, np.where(same_in | back, a - a_in, 0.0))
        out[..., i] = np.where(np.isnan(z), 0.0, slope)
    return out


def line_sample(axis, x, position, row, view_z, slopes, projection):
    """glsl/core/lines.glsl line_sample: view z of the line's point at input major coordinate
    x and 16.16 minor ``position``, following the surface of texel ``row``; and the point's
    position (cx, cy) in input texel-index coordinates (view_position adds the +0.5). NaN past
    a receding plane's horizon."""
    minor = (position - FIX_ONE // 2) / FIX_ONE
    tx, ty = (x, row) if axis == 0 else (row, x)
    z = view_z[ty, tx]
    offset = minor - row
    pair = slopes[ty, tx][:, 2:4] if axis == 0 else slopes[ty, tx][:, 0:2]
    a = _affine(z, projection)
    e = a + np.abs(offset) * np.where(offset > 0, pair[:, 1], pair[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        zf = np.where(e * a > 0, 1.0 / e, np.nan) if projection.perspective else e   # past the horizon: sky
    z = np.where(offset == 0, z, zf)
    cx, cy = (x + 0.0 * minor, minor) if axis == 0 else (minor, x + 0.0 * minor)
    return z, cx, cy


def _sweep_orientation(o, view_z, slopes, projection, settings, normals, records):
    """glsl/core/sweep.comp for every line of one orientation (vectorised over the lines)."""
    h_in, w_in = view_z.shape
    g = settings.guard_band
    out_h, out_w = records.shape[1:3]
    n = settings.interleave
    sub = sub_size((w_in, h_in), o.cell, n)
    major, minor = sub if o.axis == 0 else sub[::-1]
    minor_in = h_in if o.axis == 0 else w_in
    cell_major = o.cell[0] if o.axis == 0 else o.cell[1]
    s = settings.sample_spacing
    cap = settings.stack_capacity
    polyline = settings.occluders == "stack"
    lines = np.arange(o.line_count)
    extents = np.array([o.samples(j, major, minor, s, o.sample_phase) for j in lines],
                       dtype=np.int64).reshape(-1, 2)
    lo, hi = extents[:, 0], extents[:, 1]
    receivers = np.maximum(hi - lo + 1, 0)
    m = settings.samples_per_receiver
    samples = np.where(receivers > 0, m * (receivers - 1) + 1, 0)     # receivers and the samples between
    if samples.size == 0 or samples.max() <= 0:
        return
    for sign in (1, -1):
        side = (-sign * o.step[0], -sign * o.step[1])
        first = n * ((lo if sign > 0 else hi) * s + o.sample_phase)
        stack = np.zeros((o.line_count, cap, 3))
        linked = np.zeros((o.line_count, cap), dtype=bool)   # continues the entry below it
        count = np.zeros(o.line_count, dtype=np.int64)
        top = np.zeros(o.line_count, dtype=np.int64)
        receiver_sky = np.zeros(o.line_count, dtype=bool)
        for t in range(int(samples.max())):
            phase = t % m
            live = lines[t < samples]
            step = first[live] + sign * s * (n // m) * t
            position = fixed_minor(o, live, step, n)
            if phase == 0:
                u = step // n
                v = o.row(live, u)
                row, x = n * v + (o.cell[1] if o.axis == 0 else o.cell[0]), n * u + cell_major
                inside = np.ones(len(live), dtype=bool)
            else:
                row, x = position // FIX_ONE, step + cell_major
                inside = (row >= 0) & (row < minor_in)
            row_c = np.clip(row, 0, minor_in - 1)
            z0 = np.where(inside, view_z[row_c, x] if o.axis == 0 else view_z[x, row_c], np.nan)
            if phase == 0:
                receiver_sky[live] = np.isnan(z0)
            # a receiver that is sky takes the samples up to the next receiver with it
            keep = ~np.isnan(z0) & ~receiver_sky[live]
            live, row, x, position = live[keep], row[keep], x[keep], position[keep]
            if live.size == 0:
                continue
            z, cx, cy = line_sample(o.axis, x, position, row, view_z, slopes, projection)
            tx, ty = (x, row) if o.axis == 0 else (row, x)
            beyond = np.isnan(z)      # past its texel's horizon: sky there; a receiver's record is neutral
            if phase == 0 and sign > 0 and beyond.any():
                bx, by = tx[beyond] - g, ty[beyond] - g
                inside = (bx >= 0) & (bx < out_w) & (by >= 0) & (by < out_h)
                records[o.slot, by[inside], bx[inside]] = 0.0
                records[o.slot, by[inside], bx[inside], 1] = 0.0 if settings.estimator == "cosine" else 1.0
            live, x, row, tx, ty, z, cx, cy = (a[~beyond] for a in (live, x, row, tx, ty, z, cx, cy))
            if live.size == 0:
                continue
            p = projection.view_position(cx, cy, z, (w_in, h_in))
            e = toward_eye(p, projection)
            best_c, best_w, _ = occluder(stack[live, top[live]], p, e, settings)
            while not polyline:   # the paper's pops; stack mode keeps the whole polyline
                below = (top[live] - 1) % cap
                b_c, b_w, _ = occluder(stack[live, below], p, e, settings)
                pop = (count[live] > 1) & (b_c >= best_c) & (b_w >= best_w)
                if not pop.any():
                    break
                top[live[pop]] = below[pop]
                count[live[pop]] -= 1
                best_c = np.where(pop, b_c, best_c)
                best_w = np.where(pop, b_w, best_w)
            qx, qy = tx - g, ty - g
            recv = (phase == 0) & (qx >= 0) & (qx < out_w) & (qy >= 0) & (qy < out_h)
            if np.any(recv):
                r = np.nonzero(recv)[0]
                pr, er = p[r], e[r]
                if normals is not None:
                    pr = on_tangent_plane(tx[r], ty[r], cx[r], cy[r], pr, view_z, normals, projection)
                    er = toward_eye(pr, projection)
                _receive(r, live, tx, ty, cx, cy, pr, er, side, sign, o.slot, stack, linked, count,
                         top, projection, settings, normals, records, (w_in, h_in), (qx, qy))
            # Stack mode keeps a polyline: a straight continuation moves the piece's end.
            top_i = top[live]
            with np.errstate(divide="ignore", invalid="ignore"):
                link = polyline & (count[live] > 0) & (np.abs(1.0 - stack[live, top_i, 2] / z) < settings.depth_tolerance)
            if settings.has_thickness:   # a step deeper than the slab is a gap, unless p's slope explains it
                step = p - stack[live, top_i]
                along = np.abs(np.sum(step * e, -1))
                grazing = np.zeros(len(live), dtype=bool)
                if normals is not None:
                    nrm = normals[ty, tx].astype(np.float64)
                    c = np.abs(np.sum(nrm * e, -1))
                    s2 = np.maximum(np.sum(nrm * nrm, -1) - c * c, 0.0)
                    across = np.sqrt(np.maximum(np.sum(step * step, -1) - along ** 2, 0.0))
                    grazing = (s2 > 0) & (along * c <= GRAZING_SLOPE * across * np.sqrt(s2))
                link &= (along <= slab_thickness(p, projection, settings)) | grazing
            d1 = stack[live, top_i] - stack[live, (top_i - 1) % cap]
            d2 = p - stack[live, top_i]
            straight = (np.linalg.norm(np.cross(d1, d2), axis=-1)
                        <= STRAIGHT_SINE * np.linalg.norm(d1, axis=-1) * np.linalg.norm(d2, axis=-1))
            extend = link & (count[live] > 1) & linked[live, top_i] & (np.sum(d1 * d2, -1) > 0) & straight
            new_top = np.where(extend, top_i, (top_i + 1) % cap)
            top[live] = new_top
            stack[live, new_top] = p
            linked[live, new_top] = link
            count[live] = np.where(extend, count[live], np.minimum(count[live] + 1, cap))


def on_tangent_plane(tx, ty, cx, cy, p, view_z, normals, projection):
    """glsl/core/sweep.comp on_tangent_plane: the receivers' line points moved along the view
    ray onto the tangent plane of their texels (centre and normal)."""
    n = normals[ty, tx].astype(np.float64)
    anchor = projection.view_position(tx, ty, view_z[ty, tx], view_z.shape[::-1])
    along = projection.view_position(cx, cy, p[:, 2] - 1.0, view_z.shape[::-1]) - p
    across = np.sum(n * along, axis=-1)
    ok = np.abs(across) > 1e-3 * np.linalg.norm(n, axis=-1) * np.linalg.norm(along, axis=-1)
    q = p + along * (np.sum(n * (anchor - p), axis=-1) / np.where(ok, across, 1.0))[:, None]
    ok &= np.abs(q[:, 2] - anchor[:, 2]) <= 0.5 * np.abs(anchor[:, 2])
    return np.where(ok[:, None], q, p)


def _receive(r, live, tx, ty, cx, cy, p, e, side, sign, slot, stack, linked, count, top, projection, settings,
             normals, records, input_size, q):
    """The receivers r (indices into the live samples; p and e already theirs) against their
    lines' stacks."""
    cap = settings.stack_capacity
    polyline = settings.occluders == "stack"
    qx, qy = q
    lr = live[r]
    if settings.estimator == "paper":
        a, b = np.ones(len(r)), np.zeros(len(r))
        hidden = np.zeros(len(r), dtype=bool)
    else:
        a, b, hidden = slice_normal((tx[r], ty[r]), (cx[r], cy[r]), p, e, side, normals, projection, input_size)
    np_len = np.hypot(a, b)
    tangent = np.full(len(r), FIXED_TANGENT) if settings.estimator == "paper" else -b / np_len
    cosine = settings.estimator == "cosine"
    cg = (np.sqrt(np.maximum(0.0, 1.0 - tangent ** 2)), -tangent)   # projected normal
    horizon = tangent.copy()
    occlusion = np.zeros(len(r))
    moments = np.zeros((len(r), 2))
    walk = count[lr] if polyline else np.minimum(count[lr], 1)
    walk = np.where(hidden, 0, walk)          # a back face receives nothing
    entry = top[lr].copy()
    c, _, dist = occluder(stack[lr, entry], p, e, settings)
    link = linked[lr, entry]
    for i in range(int(walk.max()) if len(walk) else 0):
        piece = (i > 0) & link
        newer = (c, dist)
        if i > 0:
            entry = (entry - 1) % cap
            link = linked[lr, entry]
            c, _, dist = occluder(stack[lr, entry], p, e, settings)
        rise = (i < walk) & (dist > 0) & (c > horizon)
        value = falloff(dist, settings) * (measure_to(c, cg, cosine) - measure_to(horizon, cg, cosine))
        if piece.any():
            value = np.where(piece, piece_occlusion(newer, (c, dist), horizon, c, cg, settings, cosine), value)
        occlusion += np.where(rise, value, 0.0)
        if settings.computes_bent_normals:
            hi_m, lo_m = moments_to(c, cg), moments_to(horizon, cg)
            band = np.stack([hi_m[0] - lo_m[0], hi_m[1] - lo_m[1]], -1) * falloff(dist, settings)[:, None]
            if piece.any():
                band = np.where(piece[:, None], np.stack(piece_moments(newer, (c, dist), horizon, c, cg, settings), -1),
                                band)
            moments += np.where(rise[:, None], band, 0.0)
        horizon = np.where(rise, c, horizon)
    ry, rx = qy[r], qx[r]
    if cosine:   # (occlusion, measure); the backward sweep adds its side
        open_measure = measure_to(1.0, cg, True) - measure_to(tangent, cg, True)
        record = np.stack([np_len * occlusion, np_len * open_measure], -1)
        if settings.computes_bent_normals:   # the unoccluded moments; the backward side w is -w forward
            hi_m, lo_m = moments_to(1.0, cg), moments_to(tangent, cg)
            unoccluded = np.stack([hi_m[0] - lo_m[0], sign * (hi_m[1] - lo_m[1])], -1) - moments * [1, sign]
            record = np.concatenate([record, np_len[:, None] * unoccluded], -1)
        records[slot, ry, rx] = record if sign > 0 else records[slot, ry, rx] + record
    else:
        value = tangent + occlusion
        if sign > 0:
            records[slot, ry, rx, 0] = value
        else:
            records[slot, ry, rx, 0] = np.clip(records[slot, ry, rx, 0] + value, 0.0, 2.0) * 0.5
        records[slot, ry, rx, 1] = 1.0


def _gather(orients, view_z, projection, settings, records):
    """(V, unit bent normals or None), as glsl/core/gather.comp."""
    h_in, w_in = view_z.shape
    g = settings.guard_band
    out_h, out_w = records.shape[1:3]
    s = settings.sample_spacing
    n = settings.interleave
    ty, tx = np.mgrid[g:g + out_h, g:g + out_w]
    z = view_z[ty, tx]
    obscurance = np.zeros((out_h, out_w))
    total = np.zeros((out_h, out_w))
    bent_normals = records.shape[-1] == 4
    if bent_normals:
        p = projection.view_position(tx, ty, np.nan_to_num(z), (w_in, h_in))
        e = toward_eye(p.reshape(-1, 3), projection).reshape(p.shape)
        bent = np.zeros((out_h, out_w, 3))
    for o in orients:
        mine = (tx % n == o.cell[0]) & (ty % n == o.cell[1])     # the pixels of this direction set
        uu, vv = (tx // n, ty // n) if o.axis == 0 else (ty // n, tx // n)
        spacing = o.spacing / FIX_ONE
        k0 = (uu - o.sample_phase) // s
        acc = np.zeros((out_h, out_w, records.shape[-1]))
        wsum = np.zeros((out_h, out_w))
        for dk in (0, 1):
            u = (k0 + dk) * s + o.sample_phase
            w_major = 1.0 - np.abs(u - uu) / s
            below = (vv * FIX_ONE - o.slope * u - o.base + FIX_ONE // 2) // o.spacing
            for dl in (0, 1):
                line = below + dl
                row = o.row(line, u)
                px, py = (u, row) if o.axis == 0 else (row, u)
                px, py = n * px + o.cell[0], n * py + o.cell[1]
                ok = mine & (line >= 0) & (line < o.line_count) & (w_major > 0)
                ok &= (px - g >= 0) & (px - g < out_w) & (py - g >= 0) & (py - g < out_h)
                cx, cy = np.where(ok, px, g), np.where(ok, py, g)
                w_minor = 1.0 - np.abs(row - vv) / spacing
                tz = view_z[cy, cx]
                with np.errstate(invalid="ignore", divide="ignore"):
                    w_depth = 1.0 - np.abs(1.0 - tz / z) / settings.depth_tolerance
                w = np.where(ok & (w_minor > 0) & ~np.isnan(tz) & (w_depth > 0), w_major * w_minor * w_depth, 0.0)
                w = np.nan_to_num(w)
                acc += w[..., None] * records[o.slot, cy - g, cx - g]
                wsum += w
        valid = wsum > 0
        safe = np.where(valid, wsum, 1.0)
        obscurance += np.where(valid, acc[..., 0] / safe, 0.0)
        total += np.where(valid, acc[..., 1] / safe, 0.0)
        if bent_normals:
            # the forward side w at the pixel; slices are even on screen, not in azimuth about e
            q = projection.view_position(tx - o.step[0], ty - o.step[1], np.nan_to_num(z), (w_in, h_in)) - p
            w_side = q - e * np.sum(q * e, -1, keepdims=True)
            w_side /= np.maximum(np.linalg.norm(w_side, axis=-1, keepdims=True), 1e-300)
            m = projection.matrix
            t = np.array([o.step[0] / (w_in * m[0, 0]), o.step[1] / (h_in * m[1, 1]), 0.0])
            t /= np.linalg.norm(t)
            azimuth = e[..., 2] / np.maximum(1.0 - np.sum(e * t, -1) ** 2, 1e-6)
            vec = acc[..., 2:3] * e + acc[..., 3:4] * w_side
            bent += np.where(valid[..., None], (azimuth / safe)[..., None] * vec, 0.0)
    v = np.where(total > 0, 1.0 - obscurance / np.where(total > 0, total, 1.0), 1.0)
    v = np.where(np.isnan(z), 1.0, v)
    v = np.clip(v, 0.0, 1.0)
    if not bent_normals:
        return v, None
    length = np.linalg.norm(bent, axis=-1, keepdims=True)
    bent = np.where(length > 0, bent / np.where(length > 0, length, 1.0), e)
    return v, np.where(np.isnan(z)[..., None], [0.0, 0.0, 1.0], bent)


def _smoothstep(lo, hi, x):
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def reconstruct(unmerged, view_z, projection, settings, normals, bent=None):
    """glsl/core/reconstruct.comp: each pixel merged with the direction sets of its
    neighbourhood (a tent one block wide), leaving out neighbours off the centre's tangent
    plane (depth only without normals) or facing elsewhere."""
    kernel = MERGE_KERNELS[settings.interleave]
    reach = len(kernel) // 2
    neighbours = [(dy, dx, kernel[dx + reach] * kernel[dy + reach], max(abs(dx), abs(dy)) == 1)
                  for dy in range(-reach, reach + 1) for dx in range(-reach, reach + 1) if dx or dy]
    return _merge(unmerged, view_z, projection, settings, normals, neighbours, bent)


def block_merge(unmerged, view_z, projection, settings, normals):
    """glsl/core/gather.comp BLOCK_MERGE: each pixel merged with the other pixels of its 2 x 2
    block (even rows and columns of the output) at BLOCK_MERGE_WEIGHT, with the same agreement."""
    out_h, out_w = unmerged.shape
    oy, ox = np.mgrid[0:out_h, 0:out_w] % 2           # the pixel's place in its block
    neighbours = [(by - oy, bx - ox, BLOCK_MERGE_WEIGHT, True) for by in range(2) for bx in range(2)]
    return _merge(unmerged, view_z, projection, settings, normals, neighbours)


def _merge(unmerged, view_z, projection, settings, normals, neighbours, bent=None):
    """Each pixel's V (and bent normal) merged with its ``neighbours``: (dy, dx, kernel weight,
    adjacent) with offsets as numbers or per-pixel arrays; an offset of 0 (the pixel itself) or
    outside the output adds nothing. A neighbour weighs its kernel weight times its plane
    agreement (depth only without normals) and, with normals, the normal ramp; a pixel whose
    adjacent agreeing neighbours weigh under MERGE_ALONE blends in those its depth continues to."""
    h_in, w_in = view_z.shape
    g = settings.guard_band
    out_h, out_w = unmerged.shape
    ty, tx = np.mgrid[g:g + out_h, g:g + out_w]
    z = view_z[ty, tx]
    p = projection.view_position(tx, ty, np.nan_to_num(z), (w_in, h_in))
    tolerance = MERGE_PLANE_TOLERANCE * np.linalg.norm(p, axis=-1)
    if normals is not None:
        nl = np.linalg.norm(normals, axis=-1, keepdims=True)
        unit = np.where(nl > 0, normals / np.where(nl > 0, nl, 1.0), 0.0)
    merged = [unmerged.copy(), np.ones_like(unmerged)]        # same surface: (sum, weight)
    continuous = [unmerged.copy(), np.ones_like(unmerged)]    # depth-continuous neighbours
    if bent is not None:   # the bent normals merge with V's weights
        bent_merged, bent_continuous = bent.copy(), bent.copy()
    beside = np.zeros_like(unmerged)                          # same-surface weight of the adjacent
    for dy, dx, kernel_weight, adjacent in neighbours:
        qy, qx = ty + dy, tx + dx
        inside = ((qx - g >= 0) & (qx - g < out_w) & (qy - g >= 0) & (qy - g < out_h)
                  & ~((np.asarray(dy) == 0) & (np.asarray(dx) == 0)))
        qy, qx = np.where(inside, qy, g), np.where(inside, qx, g)
        qz = view_z[qy, qx]
        d = projection.view_position(qx, qy, np.nan_to_num(qz), (w_in, h_in)) - p
        off = np.abs(d[..., 2]) if normals is None else np.abs(np.sum(d * unit[ty, tx], axis=-1))
        with np.errstate(invalid="ignore", divide="ignore"):
            w = kernel_weight * np.maximum(0.0, 1.0 - off / tolerance)
        w = np.where(inside & ~np.isnan(qz), np.nan_to_num(w), 0.0)
        value = unmerged[qy - g, qx - g]
        continuous[0] += w * value
        continuous[1] += w
        if bent is not None:
            bent_continuous += w[..., None] * bent[qy - g, qx - g]
        if normals is not None:
            w = w * _smoothstep(MERGE_NORMAL_LO, MERGE_NORMAL_HI, np.sum(unit[qy, qx] * unit[ty, tx], axis=-1))
        merged[0] += w * value
        merged[1] += w
        if bent is not None:
            bent_merged += w[..., None] * bent[qy - g, qx - g]
        if adjacent:
            beside += w
    v = merged[0] / merged[1]
    if normals is not None:      # alone on its surface: the depth-continuous neighbours' sets
        t = np.clip(beside / MERGE_ALONE, 0.0, 1.0)
        v = continuous[0] / continuous[1] * (1 - t) + v * t
    v = np.where(np.isnan(z), 1.0, v)
    if bent is None:
        return v
    t = np.clip(beside / MERGE_ALONE, 0.0, 1.0)[..., None] if normals is not None else 1.0
    b = bent_continuous / continuous[1][..., None] * (1 - t) + bent_merged / merged[1][..., None] * t
    length = np.linalg.norm(b, axis=-1, keepdims=True)
    b = np.where(length > 0, b / np.where(length > 0, length, 1.0), bent)
    return v, np.where(np.isnan(z)[..., None], [0.0, 0.0, 1.0], b)


def reference_obscurance(view_z: np.ndarray, projection, settings: Settings,
                         normals: np.ndarray | None = None, *, rotation: float = 0.0,
                         upsampled: bool = False) -> np.ndarray:
    """Visibility (float64, output size) of the line sweep; see the module docstring.
    ``rotation``: the direction sets' extra turn (lsao_gl.lsao_pass.frame_rotation);
    ``upsampled``: as :class:`lsao_gl.LSAOPass`'s (with ``block_merge``, the 2 x 2 blocks' merge)."""
    return _run(view_z, projection, settings, normals, rotation, upsampled)[0]


def reference_bent_normals(view_z: np.ndarray, projection, settings: Settings,
                           normals: np.ndarray | None = None, *, rotation: float = 0.0):
    """(V, bent normals (H, W, 3) view-space unit vectors) with ``bent_normals`` on."""
    return _run(view_z, projection, settings.replace(bent_normals=True), normals, rotation)


def _run(view_z, projection, settings, normals, rotation, upsampled=False):
    projection = Projection(projection)
    view_z = np.asarray(view_z, dtype=np.float64)
    h_in, w_in = view_z.shape
    g = settings.guard_band
    out_h, out_w = h_in - 2 * g, w_in - 2 * g
    orients = orientations(settings.directions, settings.line_spacing, settings.sample_spacing, (w_in, h_in), g,
                           settings.interleave, rotation)
    records = np.zeros((settings.orientation_count, out_h, out_w, 4 if settings.computes_bent_normals else 2))
    if settings.estimator == "paper":
        nrm = None
    elif normals is None:
        nrm = reconstruct_normals(view_z, projection)
    else:
        nrm = np.asarray(normals, dtype=np.float64)
    slopes = surface_slopes(view_z, projection, settings)
    for o in orients:
        _sweep_orientation(o, view_z, slopes, projection, settings, nrm, records)
    v, bent = _gather(orients, view_z, projection, settings, records)
    if upsampled and settings.block_merge and settings.interleave == 2:
        v = block_merge(v, view_z, projection, settings, nrm)
    elif settings.interleave > 1:
        if bent is None:
            v = reconstruct(v, view_z, projection, settings, nrm)
        else:
            v, bent = reconstruct(v, view_z, projection, settings, nrm, bent)
    return v, bent


def linearize(depth: np.ndarray, projection, linear_depth: bool = False) -> np.ndarray:
    """View z with NaN for sky, as glsl/core/linearize.comp computes it (float64)."""
    d = np.asarray(depth, dtype=np.float64)
    if linear_depth:
        with np.errstate(invalid="ignore"):
            return np.where((d > 0) & (d < SKY_LIMIT), -d, np.nan)
    return Projection(projection).view_z(d)
