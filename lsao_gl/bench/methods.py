"""The methods the accuracy report compares, each with the settings it is measured at.

Families whose falloff is the report's (LSAO's modes and the per-pixel baselines) run once per
falloff; the peers as shipped (XeGTAO, HBAO+) have falloffs of their own and run once, scored
against both."""
from __future__ import annotations

from dataclasses import dataclass

from ..lsao_pass import LSAOPass
from ..settings import PAPER_ALGORITHM, Settings
from .baselines import GTAOPass, HBAOPass, SliceMarchPass
from .peers import XEGTAO_PRESETS, HBAOPlusPass, XeGTAOPass


@dataclass(frozen=True)
class Method:
    family: str
    cls: type
    grid: tuple              # settings dicts, cheapest first (the last is the "converged" one)
    per_falloff: bool        # takes the report's falloff
    colour: str
    own_target: str | None = None   # the quantity it was built for (a references.TARGETS kind)

    def kwargs(self, settings: dict, falloff: str) -> dict:
        """Constructor arguments for one grid entry."""
        kw = dict(settings)
        if kw.pop("algorithm", None) == "paper":      # a reference configuration, not a preset
            kw["settings"] = Settings(**PAPER_ALGORITHM)
        elif "preset" in kw:    # and its overrides
            name = kw.pop("preset")
            overrides = {k: kw.pop(k) for k in list(kw) if k in Settings.__dataclass_fields__}
            kw["settings"] = Settings.preset(name, **overrides)
        if self.per_falloff:
            kw["falloff"] = falloff
        return kw


def label(settings: dict) -> str:
    """Short text of a grid entry: ``high``, ``K=16 horizon``, ``8x16``..."""
    if settings.get("algorithm") == "paper":
        return "K=16"
    if "preset" in settings:
        rest = {k: v for k, v in settings.items() if k != "preset"}
        return " ".join([settings["preset"], *(f"{k}={v:g}" for k, v in rest.items())])
    if "radius_scale" in settings:
        rest = label({k: v for k, v in settings.items() if k != "radius_scale"})
        return f"{rest} r={settings['radius_scale']:g}R"
    if "quality" in settings:
        return settings["quality"]
    if "slices" in settings:
        return f"{settings['slices']}x{settings['steps']}"
    if "directions" in settings and "steps" in settings:
        return f"{settings['directions']}x{settings['steps']}"
    short = {"directions": "K", "steps": "steps", "line_spacing": "ls", "sample_spacing": "ss",
             "stack_capacity": "cap"}
    text = " ".join(f"{short.get(k, k)}={v:g}" if not isinstance(v, str) else v for k, v in settings.items())
    return text or "defaults"


# The presets sweep at half resolution or less; full resolution is what lowers the error at this
# report's small size (docs/measurements.md): `high` at full resolution is the family's last point.
LSAO = Method("LSAO", LSAOPass, (dict(directions=4, line_spacing=2.0, sample_spacing=2), dict(preset="fast"),
                                 dict(preset="low"), dict(preset="medium"), dict(preset="high"), dict(preset="ultra"),
                                 dict(preset="high", resolution=1.0)),
              True, "tab:red")
LSAO_PAPER = Method("LSAO paper", LSAOPass, (dict(algorithm="paper"),), True, "tab:orange")
# the horizon estimator at the default's other settings, and the default's direction counts
LSAO_HORIZON = Method("LSAO horizon", LSAOPass, tuple(dict(directions=k, estimator="horizon") for k in (6, 8, 16)),
                      True, "tab:purple")
XEGTAO = Method("XeGTAO", XeGTAOPass, tuple(dict(quality=q) for q in XEGTAO_PRESETS), False, "tab:green",
                own_target="binary")
HBAO_PLUS = Method("HBAO+", HBAOPlusPass, (dict(), dict(steps=8)), False, "tab:cyan")
# The peers' defaults with a larger radius: the best a user tuning the radius by eye could get
# against a truth whose falloff is not theirs (chosen per scene and falloff in the headline).
RADIUS_SCALES = (1.5, 2.0, 3.0)
XEGTAO_RADIUS = Method("XeGTAO radius", XeGTAOPass, tuple(dict(quality="high", radius_scale=k) for k in RADIUS_SCALES),
                       False, "lime")
HBAO_PLUS_RADIUS = Method("HBAO+ radius", HBAOPlusPass, tuple(dict(radius_scale=k) for k in RADIUS_SCALES), False,
                          "teal")
HBAO_2008 = Method("HBAO 2008", HBAOPass, tuple(dict(directions=d, steps=s) for d, s in
                                                ((4, 4), (8, 8), (8, 16), (16, 16), (16, 32))), True, "tab:blue")
GTAO_BLEND = Method("GTAO one horizon", GTAOPass, tuple(dict(slices=n, steps=s) for n, s in
                                                       ((2, 8), (4, 8), (4, 16), (8, 16))), True, "tab:olive")
SLICE_MARCH = Method("slice march", SliceMarchPass, tuple(dict(slices=n, steps=s) for n, s in
                                                          ((4, 8), (4, 16), (8, 16), (8, 32), (16, 32))), True, "tab:brown")
METHODS = (LSAO, LSAO_PAPER, LSAO_HORIZON, XEGTAO, XEGTAO_RADIUS, HBAO_PLUS, HBAO_PLUS_RADIUS, HBAO_2008, GTAO_BLEND,
           SLICE_MARCH)

DESCRIPTIONS = {
    "LSAO": "LSAO's default mode (cosine estimator, polyline stack, 2x2 interleaved direction sets) at its presets, "
            "K=4 at line/sample spacing 2, and preset high at full resolution",
    "LSAO paper": "the paper's algorithm (depth only, fixed tangent, largest occluder), K=16",
    "LSAO horizon": "LSAO's horizon estimator (sin h - sin t, as HBAO) with the polyline stack",
    "XeGTAO": "XeGTAO 1.30 as shipped: presets low 1x2, medium 2x2, high 3x3 (its default), ultra 9x3 "
              "(slices x steps per side), depth MIP prefilter, Hilbert R2 noise, one denoise pass",
    "HBAO+": "HBAO+ with NVIDIA's defaults: 8 directions x 4 steps within R, bias 0.1, power 2, blur radius 4, "
             "sharpness 16 (and its 8-step option)",
    "XeGTAO radius": "XeGTAO High with its radius set to 1.5, 2 or 3 R (the best of them per scene and falloff "
                     "in the headline: what tuning the radius by eye could buy)",
    "HBAO+ radius": "HBAO+ defaults with the radius at 1.5, 2 or 3 R",
    "HBAO 2008": "HBAO (Bavoil & Sainz 2008): directions x steps, the report's falloff per step, uniform "
                 "solid angle (sin h)",
    "GTAO one horizon": "GTAO (Jimenez 2016) slices x steps, one falloff-blended horizon per side, no denoise",
    "slice march": "per-pixel slices x steps with LSAO's cosine measure and the falloff at each step "
                   "(the per-pixel twin of LSAO's default)",
}
