"""The accuracy report's tables, each built from the measured :class:`SceneData` only."""
from __future__ import annotations

from ..settings import FALLOFFS
from .frontier import frontier, time_to_reach
from .methods import HBAO_PLUS, XEGTAO, label
from .tables import markdown_table

DEFAULT = dict(preset="medium")        # LSAO's default settings
XEGTAO_DEFAULT = dict(quality="high")  # XeGTAO's default preset
HBAO_PLUS_DEFAULT = dict()
PEERS = (XEGTAO, HBAO_PLUS)


def _cell(e: dict, ms: float | None = None) -> str:
    text = f"{e['mae']:.4f} ({e['signed']:+.3f})"
    return text + (f", {ms:.1f} ms" if ms is not None else "")


def best_radius(s, peer: str, settings: dict, falloff: str):
    """The peer's defaults at R or at one of the larger radii, whichever has the lowest
    ray-traced error (None if neither was measured)."""
    entries = s.entries(f"{peer} radius", falloff) + [r for r in [s.find(peer, falloff, settings)] if r]
    return min(entries, key=lambda r: r.score("rt", falloff)["mae"]) if entries else None


def headline(scenes, falloff: str) -> list:
    rows = []
    for s in scenes:
        cells = [s.name]
        for family, settings in (("LSAO", DEFAULT), ("XeGTAO", XEGTAO_DEFAULT), ("HBAO+", HBAO_PLUS_DEFAULT)):
            r = s.find(family, falloff, settings)
            cells.append(_cell(r.score("rt", falloff), r.ms) if r else "-")
        for peer, settings in (("XeGTAO", XEGTAO_DEFAULT), ("HBAO+", HBAO_PLUS_DEFAULT)):
            r = best_radius(s, peer, settings, falloff)
            cells.append(f"{_cell(r.score('rt', falloff))} at {r.settings.get('radius_scale', 1.0):g} R" if r else "-")
        rows.append(cells)
    return markdown_table(["scene", "LSAO default (medium)", "XeGTAO High", "HBAO+ defaults",
                           "XeGTAO High, best of 1 / 1.5 / 2 / 3 R", "HBAO+, best of 1 / 1.5 / 2 / 3 R"], rows)


def _needs(points, target: float) -> str:
    """The time a frontier needs for ``target`` error, or what it converges to."""
    t = time_to_reach(points, target)
    if t is None:
        return f"not reached: converges to {min(e for _, e in points):.4f}"
    cheapest = frontier(points)[0]
    return f"<= {t:.1f} ms (its cheapest)" if cheapest[1] <= target and t == cheapest[0] else f"{t:.1f} ms"


def equal_error(scenes, falloff: str) -> list:
    """Each peer preset against LSAO's frontier, and each LSAO preset against the peers'."""
    rows = []
    for s in scenes:
        lsao = s.points("LSAO", falloff)
        for method in PEERS:
            for r in s.entries(method.family, falloff):
                e = r.score("rt", falloff)["mae"]
                t = time_to_reach(lsao, e)
                at_most = t is not None and t == frontier(lsao)[0][0]    # LSAO's cheapest already does better
                ratio = f"{'<= ' if at_most else ''}{t / r.ms:.2f}x" if t is not None else "-"
                rows.append([s.name, f"{method.family} {label(r.settings)}", f"{e:.4f}", f"{r.ms:.1f}",
                             _needs(lsao, e), ratio])
    out = markdown_table(["scene", "peer preset", "peer MAE rt", "peer ms", "LSAO needs", "LSAO / peer time"], rows)
    rows = []
    for s in scenes:
        for r in s.entries("LSAO", falloff):
            e = r.score("rt", falloff)["mae"]
            rows.append([s.name, f"LSAO {label(r.settings)}", f"{e:.4f}", f"{r.ms:.1f}"] +
                        [_needs(s.points(m.family, falloff), e) for m in PEERS])
    out += [""] + markdown_table(["scene", "LSAO setting", "MAE rt", "ms", "XeGTAO needs", "HBAO+ needs"], rows)
    return out


def converged(scenes, falloff: str, families) -> list:
    """Each family at its largest setting: what it converges to, signed (bias) and absolute."""
    rows = []
    for s in scenes:
        for family in families:
            entries = s.entries(family, falloff)
            if not entries:
                continue
            r = entries[-1]
            rt, ss = r.score("rt", falloff), r.score("ss", falloff)
            rows.append([s.name, f"{family} {label(r.settings)}", f"{r.ms:.1f}", f"{rt['mae']:.4f}",
                         f"{rt['signed']:+.4f}", f"{ss['mae']:.4f}", f"{ss['signed']:+.4f}"])
    return markdown_table(["scene", "largest setting", "ms", "MAE rt", "signed rt", "MAE ss", "signed ss"], rows)


def noise_floor(scenes) -> list:
    rows = []
    for s in scenes:
        f = s.floor
        rows.append([s.name] + [f"{f[('rt seeds', k)]['mae']:.4f}" for k in FALLOFFS] +
                    [f"{f[('ss seeds', FALLOFFS[0])]['mae']:.4f}"] +
                    [f"{f[('ss vs rt', k)]['mae']:.4f} ({f[('ss vs rt', k)]['signed']:+.4f})" for k in FALLOFFS])
    return markdown_table(["scene"] + [f"rt seed 0 vs 1 ({k})" for k in FALLOFFS] + ["ss seed 0 vs 1 (inverse_square)"]
                          + [f"ss vs rt ({k}), signed" for k in FALLOFFS], rows)


def own_target(scenes) -> list:
    rows = []
    for s in scenes:
        for r in s.entries("XeGTAO", FALLOFFS[0]):
            rows.append([s.name, label(r.settings), _cell(r.scores[("own", None)])] +
                        [_cell(r.score("rt", f)) for f in FALLOFFS])
    return markdown_table(["scene", "XeGTAO preset", "vs its own target (binary within R)"] +
                          [f"vs {f} truth" for f in FALLOFFS], rows)


def scene_table(s, falloff: str) -> list:
    rows = []
    for r in s.results:
        if r.falloff not in (None, falloff):
            continue
        rt, ss = r.score("rt", falloff), r.score("ss", falloff)
        own = _cell(r.scores[("own", None)]) if ("own", None) in r.scores else "-"
        rows.append([r.method.family, label(r.settings), f"{r.ms:.1f}", f"{rt['mae']:.4f}", f"{rt['signed']:+.4f}",
                     f"{rt['p99']:.3f}", f"{ss['mae']:.4f}", f"{ss['signed']:+.4f}", own])
    return markdown_table(["method", "settings", "ms", "MAE rt", "signed rt", "p99 rt", "MAE ss", "signed ss",
                           "own target"], rows)


def where_lsao_loses(scenes, pairs) -> list:
    """Every place the tables show LSAO behind: a method with lower ray-traced error than LSAO's
    best setting, a peer preset whose error LSAO's frontier does not reach, and the
    same-estimator pairs where the per-pixel method reaches LSAO's error in less time."""
    lines = []
    for peer, settings in (("XeGTAO", XEGTAO_DEFAULT), ("HBAO+", HBAO_PLUS_DEFAULT)):
        ratios = [(s.name, s.find("LSAO", FALLOFFS[0], DEFAULT).ms / s.find(peer, FALLOFFS[0], settings).ms)
                  for s in scenes if s.find("LSAO", FALLOFFS[0], DEFAULT) and s.find(peer, FALLOFFS[0], settings)]
        slower = [r for _, r in ratios if r > 1.0]
        if slower:
            lines.append(f"- Time: LSAO's default ({FALLOFFS[0]}) takes longer than {peer} "
                         f"{label(settings) if settings else 'defaults'} on {len(slower)} of {len(ratios)} scenes "
                         f"({min(slower):.1f}x to {max(slower):.1f}x its time).")
    for f in FALLOFFS:
        for s in scenes:
            ours = min(r.score("rt", f)["mae"] for r in s.entries("LSAO", f))
            better = sorted(((r.score("rt", f)["mae"], r) for r in s.results
                             if r.falloff in (None, f) and r.method.family != "LSAO" and r.score("rt", f)["mae"] < ours),
                            key=lambda item: item[0])
            if better:
                # the four closest, and every shipped peer among them whatever its rank
                shown = better[:4] + [b for b in better[4:] if b[1].method.family.startswith(("XeGTAO", "HBAO+"))]
                lines.append(f"- {s.name}, {f}: lower ray-traced error than LSAO's best ({ours:.4f}): " + ", ".join(
                    f"{r.method.family} {label(r.settings)} {e:.4f} ({r.ms:.1f} ms)" for e, r in shown)
                    + (f" and {len(better) - len(shown)} more" if len(better) > len(shown) else "") + ".")
    for name, factor, lsao_name, other, lsao, theirs in pairs:
        t = time_to_reach([(ms, e) for _, ms, e, _ in theirs], lsao[1])
        if t is not None and t < lsao[0]:
            lines.append(f"- {name}, {factor} R: {other} reaches {lsao_name}'s screen-space error ({lsao[1]:.4f}) in "
                         f"{t:.1f} ms against LSAO's {lsao[0]:.1f} ms.")
    return lines or ["- Nowhere in these tables."]
