"""The decision vector of the ascent (thesis Tables 8.7, 8.9, 8.12, 8.13) and its one decoder.

Layout (degrees and kilometres, the units of the thesis tables; converted to SI by :meth:`Decision.gnc`):

    ===  ======================  =====  ==========================================
    0-5  gamma_1..6_deg          deg    flight-path-angle nodes at 0, 10, 20, 30, 40 km, pull-up
    6-8  alpha_1..3_deg          deg    angle-of-attack nodes at pull-up, 60 km, cut-off
    9    pull_up_altitude_km     km
    10   cutoff_altitude_km      km     engine cut-off (MECO)
    11   max_equivalence_ratio   -
    12   delta_i0_deg            deg    lateral mode only: initial inclination deviation
    13   steepness               -      lateral mode only: b of eq 5.26
    14   x_half                  -      lateral mode only: x_1/2 of eq 5.28
    ===  ======================  =====  ==========================================
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from .settings import GncSettings, pack as pack_settings

LONGITUDINAL_NAMES = tuple([f"gamma_{i}_deg" for i in range(1, 7)] + [f"alpha_{i}_deg" for i in range(1, 4)]
                           + ["pull_up_altitude_km", "cutoff_altitude_km", "max_equivalence_ratio"])
LATERAL_NAMES = LONGITUDINAL_NAMES + ("delta_i0_deg", "steepness", "x_half")

#: thesis Table 8.13 (refined longitudinal search space), the default nominal is its centre
TABLE_8_13 = {
    "gamma_1_deg": (15.2, 24.6), "gamma_2_deg": (21.2, 28.8), "gamma_3_deg": (2.2, 3.5),
    "gamma_4_deg": (0.0, 0.5), "gamma_5_deg": (0.0, 0.5), "gamma_6_deg": (0.0, 0.5),
    "alpha_1_deg": (-1.0, 4.0), "alpha_2_deg": (-1.0, 4.0), "alpha_3_deg": (-1.0, 4.0),
    "pull_up_altitude_km": (47.5, 49.8), "cutoff_altitude_km": (60.0, 80.0), "max_equivalence_ratio": (1.0, 1.4),
}


#: the meaningful range of each parameter (closed unless noted); a value outside it is refused, whatever the bounds
DOMAIN = {
    **{f"gamma_{i}_deg": (-90.0, 90.0) for i in range(1, 7)},  # a flight-path angle
    **{f"alpha_{i}_deg": (-2.0, 13.0) for i in range(1, 4)},  # the alpha range of Table 5.11 (beyond: terminated)
    "pull_up_altitude_km": (40.0, 120.0),  # above the last fixed gamma node (40 km), below the target
    "cutoff_altitude_km": (40.0, 120.0),  # MECO below the 120 km target (and above the pull-up)
    "max_equivalence_ratio": (0.0, 10.0),  # Table 8.7's widest search space
    "delta_i0_deg": (-90.0, 90.0),  # an inclination change
    "steepness": (0.0, 100.0),  # b of eq 5.26, > 0 (Tables 5.9 / 8.12: [2, 5])
    "x_half": (0.0, 1.0),  # x_1/2 of eq 5.28, open interval
}
_OPEN_BELOW = {"steepness", "x_half"}
_OPEN_ABOVE = {"x_half"}


def domain_text(name: str) -> str:
    lo, hi = DOMAIN[name]
    return f"{'(' if name in _OPEN_BELOW else '['}{lo:g}, {hi:g}{')' if name in _OPEN_ABOVE else ']'}"


def in_domain(name: str, value: float) -> bool:
    lo, hi = DOMAIN[name]
    above = value > lo if name in _OPEN_BELOW else value >= lo
    below = value < hi if name in _OPEN_ABOVE else value <= hi
    return math.isfinite(value) and above and below


@dataclass(frozen=True)
class Decision:
    """One decision vector by parameter name (the layout of the module docstring)."""

    gamma_1_deg: float
    gamma_2_deg: float
    gamma_3_deg: float
    gamma_4_deg: float
    gamma_5_deg: float
    gamma_6_deg: float
    alpha_1_deg: float
    alpha_2_deg: float
    alpha_3_deg: float
    pull_up_altitude_km: float
    cutoff_altitude_km: float
    max_equivalence_ratio: float
    delta_i0_deg: float = 0.0
    steepness: float = 3.0
    x_half: float = 0.5
    lateral: bool = False

    def __post_init__(self):
        if not isinstance(self.lateral, bool):
            raise ValueError(f"decision field lateral must be true or false, got {self.lateral!r}")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "lateral":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"decision parameter {f.name} must be a finite number, got {v!r}")
            if not in_domain(f.name, v):
                raise ValueError(f"decision parameter {f.name} = {v!r} is outside its meaningful range "
                                 f"{domain_text(f.name)}")
        if not 40.0 <= self.pull_up_altitude_km < self.cutoff_altitude_km:
            raise ValueError("pull_up_altitude_km must lie in [40, cutoff_altitude_km) (the last fixed "
                             f"flight-path node is at 40 km); got {self.pull_up_altitude_km} and {self.cutoff_altitude_km}")
        if not self.max_equivalence_ratio >= 0.0:
            raise ValueError(f"max_equivalence_ratio must be >= 0, got {self.max_equivalence_ratio}")
        if not 0.0 < self.x_half < 1.0:
            raise ValueError(f"x_half must lie in (0, 1), got {self.x_half}")

    @classmethod
    def from_vector(cls, vector, lateral=False) -> "Decision":
        names = LATERAL_NAMES if lateral else LONGITUDINAL_NAMES
        vector = np.asarray(vector, dtype=float)
        if vector.shape != (len(names),):
            raise ValueError(f"a {'lateral' if lateral else 'longitudinal'} decision vector has {len(names)} "
                             f"entries ({', '.join(names)}), got shape {vector.shape}")
        return cls(**dict(zip(names, map(float, vector))), lateral=lateral)

    def vector(self) -> np.ndarray:
        names = LATERAL_NAMES if self.lateral else LONGITUDINAL_NAMES
        return np.array([getattr(self, n) for n in names])

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, path) -> "Decision":
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"cannot read decision vector file {path}: {exc}") from None
        if not isinstance(data, dict):
            raise ValueError(f"{path}: a decision vector file holds a JSON object of parameters by name "
                             f"(e.g. {{\"gamma_1_deg\": 20.0, ...}}), got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{path}: unknown decision parameters {unknown}; accepted: {sorted(known)}")
        missing = [n for n in LONGITUDINAL_NAMES if n not in data]
        if missing:
            raise ValueError(f"{path}: missing decision parameters {missing}")
        return cls(**data)

    def gnc(self, settings: GncSettings = GncSettings(), heading_guidance=None) -> np.ndarray:
        """The packed G&C vector (layout.G_*) of this decision vector, SI units."""
        d = math.radians
        gammas = [d(getattr(self, f"gamma_{i}_deg")) for i in range(1, 7)]
        alphas = [d(getattr(self, f"alpha_{i}_deg")) for i in range(1, 4)]
        return pack_settings(settings, gammas, alphas, self.pull_up_altitude_km * 1e3, self.cutoff_altitude_km * 1e3,
                      self.max_equivalence_ratio, heading_guidance=self.lateral if heading_guidance is None
                      else heading_guidance, delta_i0=d(self.delta_i0_deg), steepness=self.steepness,
                      x_half=self.x_half)


def nominal_decision(lateral=False, delta_i0_deg=0.0, steepness=3.0, x_half=0.5) -> Decision:
    """The centre of thesis Table 8.13 (and the given lateral parameters)."""
    centre = {k: 0.5 * (lo + hi) for k, (lo, hi) in TABLE_8_13.items()}
    return Decision(**centre, delta_i0_deg=delta_i0_deg, steepness=steepness, x_half=x_half, lateral=lateral)


def launch_heading(decision: Decision, latitude=0.0, settings: GncSettings = GncSettings()) -> float:
    """Ground heading at take-off [rad] (Table 5.12): the commanded heading of eq 5.29 at h = 0, so a
    lateral run starts on its reference (eq 5.15-5.16 for the target inclination when delta_i0 = 0)."""
    from ..model.environment.earth import OMEGA_EARTH, R_EARTH_MEAN
    from .reference import commanded_heading

    delta_i0 = math.radians(decision.delta_i0_deg) if decision.lateral else 0.0
    return float(commanded_heading(0.0, latitude, settings.target_inclination, decision.pull_up_altitude_km * 1e3,
                                   delta_i0, decision.steepness, decision.x_half, settings.target_speed,
                                   OMEGA_EARTH * R_EARTH_MEAN))
