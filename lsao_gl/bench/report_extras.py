"""Two sections of the accuracy report that need no references: LSAO's modes on the analytic
targets (a crease with its integrated obscurance, planes up to grazing), and every method's
time as the resolution grows (the paper's scaling table redone, with the peers)."""
from __future__ import annotations

import numpy as np
from tqdm import tqdm

from ..lsao_pass import LSAOPass
from ..render import Camera, courtyard
from ..settings import PAPER_ALGORITHM, Settings
from .baselines import HBAOPass
from .harness import Harness
from .peers import HBAOPlusPass, XeGTAOPass
from .tables import markdown_table

CREASE_MODES = [("paper (the paper's mode)", dict(estimator="paper", occluders="largest")),
                ("horizon, largest", dict(estimator="horizon", occluders="largest")),
                ("horizon, stack", dict(estimator="horizon")), ("cosine, largest", dict(occluders="largest")),
                ("cosine, stack (default)", {})]
SCALING_SIZES = [(800, 600), (1280, 720), (1920, 1080), (2560, 1600)]


def analytic_targets(ctx) -> list:
    """The crease against its integrated obscurance, and planes at every tilt up to grazing
    (V must stay >= 0.99 wherever normals are used)."""
    from ..functional import ambient_obscurance
    from ..testing import analytic
    case = analytic.crease_case()
    rows = []
    for label, mode in CREASE_MODES:
        cells = [label]
        for normals in (case.frame.normals, None):
            v = ambient_obscurance(case.frame.depth, case.frame.projection, normals=normals, radius=0.5, ctx=ctx,
                                   **mode)
            cells.append(f"{np.abs(v - case.exact)[case.floor].mean():.4f}")
        rows.append(cells[:2] + ["(ignores normals)"] if mode.get("estimator") == "paper" else cells)
    tilts = (0, 40, 80, 85, 89)
    plane_rows = []
    for label, mode in CREASE_MODES:
        cells = [label]
        for tilt in tilts:
            frame = analytic.plane_frame((96, 96), tilt, fov=min(60.0, 1.6 * (90 - tilt)))
            given = ambient_obscurance(frame.depth, frame.projection, normals=frame.normals, radius=1.0, ctx=ctx, **mode)
            rebuilt = ambient_obscurance(frame.depth, frame.projection, radius=1.0, ctx=ctx, **mode)
            cells.append(f"{given.min():.3f} / {rebuilt.min():.3f}")
        plane_rows.append(cells)
    return ["## Analytic targets", "",
            "Crease (160x160, K = 16, R = 0.5): mean |V - exact| over floor pixels 0.01..1.5 from the wall, the "
            "exact value integrated numerically (target: <= 0.02 in the default mode).", "",
            *markdown_table(["mode", "normals given", "normals from depth"], rows), "",
            "Planes (96x96, K = 16, R = 1): the lowest V anywhere, normals given / reconstructed from depth "
            "(target: >= 0.99 in every mode that uses normals; the paper's mode ignores them and darkens grazing "
            "planes by design).", "",
            *markdown_table(["mode"] + [f"tilt {t} deg" for t in tilts], plane_rows), ""]


def scaling(ctx, repeats: int, sizes=SCALING_SIZES) -> list:
    """The paper's scaling table (LSAO against HBAO K=16 N=32) with XeGTAO High and HBAO+."""
    rows = []
    yard = courtyard()
    runs = (("paper", LSAOPass, dict(settings=Settings(**PAPER_ALGORITHM))), ("default", LSAOPass, {}),
            ("HBAO", HBAOPass, dict(directions=16, steps=32)), ("XeGTAO", XeGTAOPass, {}), ("HBAO+", HBAOPlusPass, {}))
    for size in tqdm(sizes, desc="scaling", unit="size", leave=False, disable=None):
        cam = Camera.framing(yard.bounds, yaw=30, pitch=25)
        cam.zoom(0.65)
        h = Harness(ctx, size, 0, max(2, repeats // 2))
        frame = h.frame(yard, cam)
        passes = [h.open(cls, frame, **kw) for _, cls, kw in runs]
        t = dict(zip([name for name, _, _ in runs], h.times(passes, frame)))
        for p in passes:
            p.release()
        frame.release()
        h.release()
        rows.append([f"{size[0]}x{size[1]}", f"{t['paper']:.1f}", f"{t['HBAO'] / t['paper']:.1f}x", f"{t['default']:.1f}",
                     f"{t['HBAO'] / t['default']:.1f}x", f"{t['HBAO']:.1f}", f"{t['XeGTAO']:.1f}", f"{t['HBAO+']:.1f}",
                     f"{t['default'] / t['XeGTAO']:.1f}x"])
    return ["## Scaling with resolution (the paper's table redone, with the peers)", "",
            "Courtyard, no guard band, CPU time on this machine (see docs/gpu.md for the GPU command). The paper "
            "(GTX 480): HBAO / LSAO 7x, 9.5x, 17.7x, 26x for its estimator (our paper mode).", "",
            *markdown_table(["resolution", "LSAO paper K=16 ms", "HBAO / paper", "LSAO default ms", "HBAO / default",
                             "HBAO 2008 16x32 ms", "XeGTAO High ms", "HBAO+ ms", "LSAO default / XeGTAO High"], rows), ""]
