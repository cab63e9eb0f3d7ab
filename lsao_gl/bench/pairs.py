"""What the sweep itself buys: each LSAO estimator against a per-pixel method that computes the
same estimator (HBAO 2008 for the horizon estimator; the slice march for the cosine one), at
R, 4 R and 16 R of the scene's radius. Per-pixel methods step over the projected radius, so
their samples thin out as it grows; a sweep visits every texel whatever the radius."""
from __future__ import annotations

from ..lsao_pass import LSAOPass
from ..settings import Settings
from .baselines import HBAOPass, SliceMarchPass
from .frontier import errors, frontier, time_to_reach
from .references import RayHits
from .tables import markdown_table

FACTORS = (1, 4, 16)
# The sweep at the per-pixel methods' resolution (the presets sweep at half of it or less).
FULL_RESOLUTION = Settings(resolution=1.0, dense_occluders=True, stack_capacity=16)
PAIRS = (("LSAO horizon (full resolution)", dict(settings=FULL_RESOLUTION.replace(estimator="horizon")), "HBAO 2008",
          HBAOPass, ((8, 8), (8, 16), (16, 16), (16, 32), (16, 64))),
         ("LSAO full resolution", dict(settings=FULL_RESOLUTION), "slice march", SliceMarchPass,
          ((4, 16), (8, 16), (8, 32), (16, 32), (16, 64))))
QUICK_GRID = ((4, 8), (8, 16))


def _grid_kwargs(cls, counts) -> dict:
    a, b = counts
    return dict(directions=a, steps=b) if cls is HBAOPass else dict(slices=a, steps=b)


def measure_pairs(harness, scene_entries, *, quick: bool = False, progress=None) -> list:
    """Rows (scene, factor, pair name, lsao (ms, ss, rt), per-pixel [(counts, ms, ss, rt)])."""
    rows = []
    factors = FACTORS[:2] if quick else FACTORS
    for name, scene, camera in scene_entries:
        frame = harness.frame(scene, camera)
        hits = RayHits(frame.triangles, frame.world_p, frame.world_n, rays=64 if quick else 256)
        shape = (harness.size[1], harness.size[0])
        for factor in factors:
            radius = factor * frame.radius
            ss = harness.screen_space_reference(frame, radius=radius,
                                                **(dict(azimuths=8, elevations=8, steps=48) if quick else {}))
            rt = hits.visibility(radius).reshape(shape)

            def score(v):
                return errors(v, ss, frame.mask)["mae"], errors(v, rt, frame.mask)["mae"]

            passes, scores, entries = [], [], []
            try:
                for lsao_name, lsao_settings, other, cls, grid in PAIRS:
                    runs = [(LSAOPass, lsao_settings)] + [(cls, _grid_kwargs(cls, c)) for c in (QUICK_GRID if quick else grid)]
                    for run_cls, kw in runs:
                        passes.append(harness.open(run_cls, frame, radius=radius, **kw))
                        scores.append(score(passes[-1].read()))
                        if progress is not None and run_cls is not LSAOPass:
                            progress.update()
                    entries.append((lsao_name, other, [c for c in (QUICK_GRID if quick else grid)]))
                times = harness.times(passes, frame)
            finally:
                for p in passes:
                    p.release()
            at = 0
            for lsao_name, other, grid in entries:
                lsao = (times[at], *scores[at])
                theirs = [(c, times[at + 1 + i], *scores[at + 1 + i]) for i, c in enumerate(grid)]
                at += 1 + len(grid)
                rows.append((name, factor, lsao_name, other, lsao, theirs))
        frame.release()
    return rows


def pair_steps(scene_count: int, quick: bool) -> int:
    grid = len(QUICK_GRID) if quick else len(PAIRS[0][4])
    return scene_count * (2 if quick else len(FACTORS)) * len(PAIRS) * grid


def pairs_table(rows) -> list:
    table = []
    for name, factor, lsao_name, other, lsao, theirs in rows:
        pts = [(ms, e_ss) for _, ms, e_ss, _ in theirs]
        t = time_to_reach(pts, lsao[1])
        needs = (f"{t:.1f} ms ({t / lsao[0]:.1f}x LSAO)" if t is not None
                 else f"not reached: converges to {min(e for _, e in pts):.4f}")
        counts, ms, e_ss, e_rt = theirs[-1]
        best_time, best_ss = frontier(pts)[0]
        table.append([name, f"{factor} R", f"{lsao_name} vs {other}", f"{lsao[0]:.1f}", f"{lsao[1]:.4f}",
                      f"{lsao[2]:.4f}", needs, f"{counts[0]}x{counts[1]}: {ms:.1f} ms, {e_ss:.4f} / {e_rt:.4f}",
                      f"{best_time:.1f} ms, {best_ss:.4f}"])
    return markdown_table(["scene", "radius", "pair", "LSAO ms", "LSAO MAE ss", "LSAO MAE rt",
                           "per-pixel time for LSAO's ss error", "per-pixel largest: ms, MAE ss / rt",
                           "per-pixel cheapest: ms, MAE ss"], table)
