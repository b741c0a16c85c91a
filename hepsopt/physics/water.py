"""Calm-water resistance: Holtrop-Mennen (1982/1984) complete, a bluff-hull variant and a towing-tank table.

All functions take floats or CasADi symbols. The hull-form constants (c1, c5, c7, c15, c16, m1,
lambda, i_E, L_R) depend only on the geometry, so they may be symbolic too (the draft follows the
mass). SI units throughout: lengths m, areas m2, volumes m3, speeds m/s, forces N.

Holtrop-Mennen as published: J. Holtrop and G.G.J. Mennen, "An approximate power prediction method",
ISP 29 (335), 1982, and J. Holtrop, "A statistical re-analysis of resistance and propulsion data",
ISP 31 (363), 1984. ``version="1982"`` uses the 1982 form factor (c12, c13) and wave exponent
``m2 = c15 C_P^2 exp(-0.1 Fn^-2)``; ``"1984"`` the re-analysed form factor (c14) and
``m4 = 0.4 c15 exp(-0.034 Fn^-3.29)``. The high-speed branch (Fn >= 0.55, c17 and m3) and the
interpolation for 0.40 < Fn < 0.55 between the two branches' values *at Fn = 0.40 and Fn = 0.55*
are the 1984 paper's and serve both versions. The bulb (c2, c3, R_B, its terms in S and C_A) and the
appendages (S_APP, 1 + k2) are in; both are zero for the amphibious vehicle.

Validity (:data:`HOLTROP_MENNEN_RANGES`): the regression's data base (Holtrop 1984, Table 1, the
union of its ship types) spans 0.55 <= C_P <= 0.85, 3.9 <= L/B <= 9.5, 2.1 <= B/T <= 4.0 and
Fn <= 0.45 (0.5 at most for the high-speed branch's few hulls). A 4 m, 1.75 m wide wheeled hull is
outside it (L/B 2.3, B/T 9.9): the 1984 high-speed branch's c17 holds (L/B - 2)^1.40692, which is
0.17 there, and the wave resistance collapses above Fn 0.5. ``holtrop_bluff`` therefore keeps only the
viscous part (friction with the form factor, correlation allowance, transom) and adds the
separated-flow drag of the blunt bow, wheel wells and wheels, 1/2 rho C_D A_x V^2 on the immersed
midship area A_x = C_M B T (see :func:`bluff_drag`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .ranges import Range, outputs
from .smooth import select, smax, smin

#: The data base of the Holtrop-Mennen regression (Holtrop 1984, Table 1, all ship types together).
HOLTROP_MENNEN_RANGES: tuple[Range, ...] = (
    Range("holtrop_mennen", "Fn", 0.0, 0.45, "Holtrop 1984 Table 1: Fn up to 0.45 (frigates, containerships)"),
    Range("holtrop_mennen", "C_P", 0.55, 0.85, "Holtrop 1984 Table 1"),
    Range("holtrop_mennen", "L/B", 3.9, 9.5, "Holtrop 1984 Table 1"),
    Range("holtrop_mennen", "B/T", 2.1, 4.0, "Holtrop 1984 Table 1"),
)
#: The form factor's regression has the same data base; the bluff-hull model keeps it, so its ranges
#: apply there too, with the bluff drag's own speed range (a constant C_D: the displacement regime).
BLUFF_RANGES: tuple[Range, ...] = (
    Range("holtrop_bluff", "Fn", 0.0, 0.5, "constant C_D: displacement speeds, below the hump at Fn ~ 0.5"),
    Range("holtrop_bluff", "C_P", 0.55, 0.85, "form factor 1+k1: Holtrop 1984 Table 1"),
    Range("holtrop_bluff", "L/B", 3.9, 9.5, "form factor 1+k1: Holtrop 1984 Table 1"),
    Range("holtrop_bluff", "B/T", 2.1, 4.0, "form factor 1+k1: Holtrop 1984 Table 1"),
)


#: A towing-tank table holds between its points; above the last speed it is an extrapolation.
TABLE_RANGES: tuple[Range, ...] = (
    Range("resistance_table", "V/V_max", 0.0, 1.0, "the measured speeds: above the table's last speed R is "
          "extrapolated as a + b V^2"),
)


def ittc57_cf(reynolds: Any) -> Any:
    """ITTC-1957 model-ship correlation line C_F = 0.075 / (log10 Rn - 2)^2 (Rn floored at 1e4)."""
    rn = smax(reynolds, 1.0e4, 1.0e3)
    return 0.075 / (ca.log10(rn) - 2.0) ** 2


@dataclass(frozen=True)
class HullForm:
    """Geometry of an immersed hull: L_WL, B, T (mean draft) (m), displaced volume (m3), form coefficients,
    and the optional bulb (``bulb_area_m2`` A_BT, ``bulb_centre_m`` h_B above the keel), forward draft
    ``draft_fwd_m`` T_F (default: T) and appendages (``appendage_area_m2`` S_APP with ``appendage_form_factor``
    1 + k2)."""

    length_m: Any
    beam_m: Any
    draft_m: Any
    volume_m3: Any
    midship_coefficient: Any
    waterplane_coefficient: Any
    lcb_percent: Any = 0.0
    stern_shape_coefficient: Any = 0.0
    transom_area_m2: Any = 0.0
    bulb_area_m2: Any = 0.0
    bulb_centre_m: Any = 0.0
    draft_fwd_m: Any = None
    appendage_area_m2: Any = 0.0
    appendage_form_factor: Any = 1.0

    @property
    def forward_draft_m(self) -> Any:
        """T_F (m): the forward draft, the mean draft when none is given."""
        return self.draft_m if self.draft_fwd_m is None else self.draft_fwd_m

    @property
    def block_coefficient(self) -> Any:
        """C_B = volume / (L B T), eq (13)."""
        return self.volume_m3 / (self.length_m * self.beam_m * self.draft_m)

    @property
    def prismatic_coefficient(self) -> Any:
        """C_P = C_B / C_M."""
        return self.block_coefficient / self.midship_coefficient

    @property
    def run_length_m(self) -> Any:
        """Length of run L_R = L (1 - C_P + 0.06 C_P lcb / (4 C_P - 1))."""
        cp = self.prismatic_coefficient
        return self.length_m * (1.0 - cp + 0.06 * cp * self.lcb_percent / (4.0 * cp - 1.0))


def wetted_surface_m2(h: HullForm) -> Any:
    """Wetted surface of the hull, eq (12) (Holtrop-Mennen), with the bulb term 2.38 A_BT / C_B."""
    cb = h.block_coefficient
    return h.length_m * (2.0 * h.draft_m + h.beam_m) * ca.sqrt(h.midship_coefficient) * (
        0.4530 + 0.4425 * cb - 0.2862 * h.midship_coefficient - 0.003467 * h.beam_m / h.draft_m
        + 0.3696 * h.waterplane_coefficient
    ) + 2.38 * h.bulb_area_m2 / cb


def form_factor(h: HullForm, version: str = "1984") -> Any:
    """Form factor 1 + k1 of the bare hull: the 1984 regression (c14) or the 1982 one (c12, c13)."""
    cp = h.prismatic_coefficient
    L = h.length_m
    if version == "1982":
        tl = h.draft_m / L
        c12 = select(tl >= 0.05, tl**0.2228446,
                     select(tl > 0.02, 48.20 * smax(tl - 0.02, 0.0) ** 2.078 + 0.479948, 0.479948))
        c13 = 1.0 + 0.003 * h.stern_shape_coefficient
        return c13 * (0.93 + c12 * (h.beam_m / h.run_length_m) ** 0.92497 * (0.95 - cp) ** -0.521448
                      * (1.0 - cp + 0.0225 * h.lcb_percent) ** 0.6906)
    if version != "1984":
        raise ValueError(f"Holtrop-Mennen version must be '1982' or '1984', got {version!r}")
    c14 = 1.0 + 0.011 * h.stern_shape_coefficient
    return 0.93 + 0.487118 * c14 * (h.beam_m / L) ** 1.06806 * (h.draft_m / L) ** 0.46106 * (
        L / h.run_length_m
    ) ** 0.121563 * (L**3 / h.volume_m3) ** 0.36486 * (1.0 - cp) ** -0.604247


def _c7(h: HullForm) -> Any:
    bl = h.beam_m / h.length_m
    return select(bl < 0.11, 0.229577 * bl ** (1.0 / 3.0), select(bl < 0.25, bl, 0.5 - 0.0625 / bl))


def entrance_angle_deg(h: HullForm) -> Any:
    """Half angle of entrance i_E (deg), the regression of Holtrop & Mennen (1982)."""
    L, B = h.length_m, h.beam_m
    cp = h.prismatic_coefficient
    return 1.0 + 89.0 * ca.exp(
        -((L / B) ** 0.80856) * (1.0 - h.waterplane_coefficient) ** 0.30484
        * (1.0 - cp - 0.0225 * h.lcb_percent) ** 0.6367 * (h.run_length_m / B) ** 0.34574
        * (100.0 * h.volume_m3 / L**3) ** 0.16302
    )


def bulb_coefficients(h: HullForm) -> tuple[Any, Any]:
    """(c3, c2) of the bulb: c3 = 0.56 A_BT^1.5 / (B T (0.31 sqrt(A_BT) + T_F - h_B)), c2 = exp(-1.89 sqrt(c3))."""
    abt = h.bulb_area_m2
    c3 = 0.56 * abt**1.5 / (h.beam_m * h.draft_m * (0.31 * ca.sqrt(abt) + h.forward_draft_m - h.bulb_centre_m))
    return c3, ca.exp(-1.89 * ca.sqrt(c3))


def _wave_branches(h: HullForm, fn: Any, version: str) -> tuple[Any, Any]:
    """R_W / (rho g volume) of the low-speed (Fn <= 0.40) and high-speed (Fn >= 0.55) formulas at ``fn``."""
    L, B, T, vol = h.length_m, h.beam_m, h.draft_m, h.volume_m3
    cp = h.prismatic_coefficient
    _, c2 = bulb_coefficients(h)
    c5 = 1.0 - 0.8 * h.transom_area_m2 / (B * T * h.midship_coefficient)
    c1 = 2223105.0 * _c7(h) ** 3.78613 * (T / B) ** 1.07961 * (90.0 - entrance_angle_deg(h)) ** -1.37565
    c16 = select(cp < 0.8, 8.07981 * cp - 13.8673 * cp**2 + 6.984388 * cp**3, 1.73014 - 0.7067 * cp)
    m1 = 0.0140407 * L / T - 1.75254 * vol ** (1.0 / 3.0) / L - 4.79323 * B / L - c16
    slender = L**3 / vol
    c15 = select(slender < 512.0, -1.69385,
                 select(slender > 1726.91, 0.0, -1.69385 + (L / vol ** (1.0 / 3.0) - 8.0) / 2.36))
    if version == "1982":
        m_cos = c15 * cp**2 * ca.exp(-0.1 * fn**-2)
    else:
        m_cos = c15 * 0.4 * ca.exp(-0.034 * fn**-3.29)
    lam = select(L / B < 12.0, 1.446 * cp - 0.03 * L / B, 1.446 * cp - 0.36)
    d = -0.9
    low = c1 * c2 * c5 * ca.exp(m1 * fn**d + m_cos * ca.cos(lam * fn**-2))
    c17 = 6919.3 * h.midship_coefficient**-1.3346 * (vol / L**3) ** 2.00977 * smax(L / B - 2.0, 1e-6) ** 1.40692
    m3 = -7.2035 * (B / L) ** 0.326869 * (T / B) ** 0.605375
    high = c17 * c2 * c5 * ca.exp(m3 * fn**d + m_cos * ca.cos(lam * fn**-2))
    return low, high


def wave_speed_factor(h: HullForm, froude: Any, version: str = "1984") -> Any:
    """Wave resistance per unit displaced weight, R_W / (rho g volume).

    The low-speed formula for Fn <= 0.40, the high-speed one for Fn >= 0.55 and, between, the 1984
    interpolation ``R_W(0.40) + (10 Fn - 4) (R_W(0.55) - R_W(0.40)) / 1.5`` of the two formulas' values
    at Fn = 0.40 and 0.55. Fn is floored at 0.02, where the factor is already below 1e-20.
    """
    fn = smax(froude, 0.02, 1e-5)
    low, high = _wave_branches(h, fn, version)
    low_40, _ = _wave_branches(h, 0.40, version)
    _, high_55 = _wave_branches(h, 0.55, version)
    blend = low_40 + (10.0 * fn - 4.0) * (high_55 - low_40) / 1.5
    return select(fn <= 0.4, low, select(fn >= 0.55, high, blend))


def transom_c6(speed: Any, transom_area_m2: Any, beam_m: Any, waterplane_coefficient: Any) -> Any:
    """Holtrop-Mennen transom coefficient c6 = 0.2 (1 - 0.2 F_nT), 0 for F_nT >= 5 (continuous)."""
    area = smax(transom_area_m2, 1e-9)
    fnt = speed / ca.sqrt(2.0 * 9.81 * area / (beam_m + beam_m * waterplane_coefficient))
    return 0.2 * smax(1.0 - 0.2 * fnt, 0.0)


def correlation_allowance(length_m: Any, block_coefficient: Any, draft_fwd_m: Any, c2: Any = 1.0) -> Any:
    """Model-ship correlation allowance C_A (Holtrop-Mennen 1982), ``c2`` the bulb coefficient (1: no bulb)."""
    c4 = smin(draft_fwd_m / length_m, 0.04)
    return (0.006 * (length_m + 100.0) ** -0.16 - 0.00205
            + 0.003 * ca.sqrt(length_m / 7.5) * block_coefficient**4 * c2 * (0.04 - c4))


def bulb_resistance(h: HullForm, speed: Any, rho: Any, gravity: Any = 9.81) -> Any:
    """Additional pressure resistance of the bulb near the surface R_B (N), 0 without a bulb."""
    abt = h.bulb_area_m2
    tf, hb = h.forward_draft_m, h.bulb_centre_m
    pb = smax(0.56 * ca.sqrt(abt) / (tf - 1.5 * hb), 1e-3)  # no bulb: exp(-3 / P_B^2) = 0
    fni = speed / ca.sqrt(gravity * (tf - hb - 0.25 * ca.sqrt(abt)) + 0.15 * speed**2)
    return 0.11 * ca.exp(-3.0 * pb**-2) * fni**3 * abt**1.5 * rho * gravity / (1.0 + fni**2)


def froude_number(speed: Any, length_m: Any, gravity: float = 9.81) -> Any:
    """Fn = V / sqrt(g L)."""
    return speed / ca.sqrt(gravity * length_m)


def bluff_drag(speed: Any, section_area_m2: Any, drag_coefficient: Any, rho: Any) -> Any:
    """Separated-flow drag of a bluff wheeled hull, 1/2 rho C_D A_x V^2 (N).

    ``section_area_m2`` A_x is the immersed midship area C_M B T; C_D lumps the blunt bow, the wheel
    wells and the wheels (and the wave making a regression for slender ships cannot give this hull).
    The paper's own transition constant R_TR = 850.5 d V^2 = 1/2 rho (C_M B d) V^2 is this term with
    C_D = 1 on the midship area, not Holtrop-Mennen's transom term.
    """
    return 0.5 * rho * drag_coefficient * section_area_m2 * speed**2


def holtrop_mennen(h: HullForm, speed: Any, rho: Any, nu: Any, gravity: Any = 9.81, transom: str = "holtrop",
                   version: str = "1984") -> dict[str, Any]:
    """Components of the calm-water resistance (N) of a hull at ``speed`` (m/s), eq (8).

    ``R_T = R_F (1 + k1) + R_APP + R_W + R_B + R_TR + R_A``. ``transom="holtrop"``: R_TR = 1/2 rho V^2 A_T
    c6 (standard); ``"paper"``: C_6 = 1 on the midship area C_M B T, as the paper's transition constants
    (eq 25, 850.5 d V^2) have it. Returns ``R_F`` (with form factor), ``R_F0`` (without), ``R_APP``,
    ``R_W``, ``R_B``, ``R_TR``, ``R_A``, ``R_T``, plus ``S``, ``C_F``, ``C_A`` and ``form_factor``.
    """
    if transom not in ("holtrop", "paper"):
        raise ValueError(f"transom must be 'holtrop' or 'paper', got {transom!r}")
    out = _holtrop_terms(ImmersedHull.level(h), speed, rho, nu, gravity, transom, version)
    out["R_T"] = sum(out[n] for n in ("R_F", "R_APP", "R_W", "R_B", "R_TR", "R_A"))
    return out


def _holtrop_terms(hull: ImmersedHull, speed: Any, rho: Any, nu: Any, gravity: Any, transom: str,
                   version: str) -> dict[str, Any]:
    """Holtrop-Mennen's terms for an immersed hull, the regressions (1 + k1, C_A, the wave factor, bulb,
    appendages) from its level ``form``; the volume-bound terms (R_W, R_B, R_APP) follow the immersed volume."""
    form = hull.form
    v2 = speed**2
    cf = ittc57_cf(speed * hull.length_m / nu)
    k1 = form_factor(form, version)
    _, c2 = bulb_coefficients(form)
    c_a = correlation_allowance(form.length_m, form.block_coefficient, form.forward_draft_m, c2)
    share = hull.volume_m3 / form.volume_m3
    rf0 = 0.5 * rho * v2 * hull.wetted_area_m2 * cf
    if transom == "paper":
        rtr = 0.5 * rho * v2 * hull.section_area_m2
    else:
        rtr = 0.5 * rho * v2 * hull.transom_area_m2 * transom_c6(speed, hull.transom_area_m2, hull.beam_m,
                                                                 form.waterplane_coefficient)
    return {"R_F": rf0 * k1, "R_F0": rf0,
            "R_APP": 0.5 * rho * v2 * form.appendage_area_m2 * form.appendage_form_factor * cf * share,
            "R_W": rho * gravity * hull.volume_m3 * wave_speed_factor(
                form, froude_number(speed, form.length_m, gravity), version),
            "R_B": bulb_resistance(form, speed, rho, gravity) * share, "R_TR": rtr,
            "R_A": 0.5 * rho * v2 * hull.wetted_area_m2 * c_a, "S": hull.wetted_area_m2, "C_F": cf, "C_A": c_a,
            "form_factor": k1}


def hull_form_ratios(h: HullForm, speed: Any, gravity: Any = 9.81) -> dict[str, Any]:
    """The dimensionless numbers the validity ranges speak of: ``Fn``, ``C_P``, ``L/B``, ``B/T``."""
    return {"Fn": froude_number(speed, h.length_m, gravity), "C_P": h.prismatic_coefficient,
            "L/B": h.length_m / h.beam_m, "B/T": h.beam_m / h.draft_m}


#: ITTC Recommended Procedure 7.5-02-01-03 (2011), "Fresh water and seawater properties", at 15 C and
#: 101.325 kPa, seawater of absolute salinity 35.16504 g/kg: name -> (density kg/m3, kinematic viscosity m2/s)
WATER_PROPERTIES: dict[str, tuple[float, float]] = {"fresh": (999.1026, 1.1386e-6), "sea": (1026.0210, 1.1892e-6)}


def design_draft_m(vehicle: Any) -> Any:
    """Level floating draft (m) of the hull at its design displacement ``hull_design_mass_kg``."""
    return vehicle.hull_design_mass_kg / (vehicle.water_density_kg_m3 * vehicle.hull_waterline_length_m
                                          * vehicle.hull_beam_m * vehicle.block_coefficient)


def hull_afloat(vehicle: Any, mass_kg: Any | None = None, transom_scales: bool = False) -> HullForm:
    """The level, floating hull of a vehicle: draft from Archimedes with the vehicle's C_B.

    ``transom_scales``: the immersed transom area follows the draft, A_T (T / T_design) (the vehicle's
    ``transom_area_m2`` is the area at the design draft); otherwise it is that area at every draft.
    """
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    L, B, cb = vehicle.hull_waterline_length_m, vehicle.hull_beam_m, vehicle.block_coefficient
    volume = m / vehicle.water_density_kg_m3
    draft = volume / (L * B * cb)
    transom = vehicle.transom_area_m2 * (draft / design_draft_m(vehicle) if transom_scales else 1.0)
    return HullForm(L, B, draft, volume, vehicle.midship_coefficient, vehicle.waterplane_coefficient,
                    vehicle.lcb_percent, vehicle.stern_shape_coefficient, transom)


# --- a towing-tank resistance curve ---------------------------------------------------------------------

@dataclass(frozen=True)
class ResistanceTable:
    """A measured resistance curve R(V) of the hull at its design displacement (``hull_design_mass_kg``).

    Interpolated by a monotone cubic Hermite spline (PCHIP slopes: C1, no overshoot, exact at the points);
    below the first point R = R_0 (V / V_0)^2, above the last one R grows as V^2 with the last point's
    slope matched (C1). Other displacements scale by (displacement / design)^(2/3), the Admiralty law at
    equal speed (:func:`hull_resistance`).
    """

    speed_m_s: tuple[float, ...]
    resistance_N: tuple[float, ...]  # noqa: N815
    source: str = ""

    @property
    def speed_range(self) -> tuple[float, float]:
        """(first, last) tabulated speed, m/s."""
        return self.speed_m_s[0], self.speed_m_s[-1]

    def __call__(self, speed: Any) -> Any:
        """R (N) at ``speed`` (m/s): floats or CasADi symbols."""
        from scipy.interpolate import PchipInterpolator

        v = np.asarray(self.speed_m_s, float)
        r = np.asarray(self.resistance_N, float)
        slopes = PchipInterpolator(v, r).derivative()(v)
        x = smax(speed, 0.0)
        out = r[0] * (x / v[0]) ** 2
        for i in range(v.size - 1):
            h = v[i + 1] - v[i]
            t = (x - v[i]) / h
            h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
            seg = h00 * r[i] + h10 * h * slopes[i] + h01 * r[i + 1] + h11 * h * slopes[i + 1]
            out = select(x >= v[i], seg, out)
        # above the table: a + b V^2 through the last point with its slope
        b = slopes[-1] / (2.0 * v[-1])
        tail = r[-1] + b * (x**2 - v[-1] ** 2)
        return select(x > v[-1], tail, out)


@functools.lru_cache(maxsize=16)
def load_resistance_table(path: str) -> ResistanceTable:
    """Read a CSV of speed and resistance: a header naming ``speed_m_s`` or ``speed_kmh`` and
    ``resistance_N``; at least two rows, speeds increasing and positive, resistances positive.
    Raises :class:`hepsopt.errors.InputError` naming the problem."""
    import csv
    from pathlib import Path

    from ..errors import InputError

    p = Path(path)
    if not p.is_file():
        raise InputError(f"resistance_table file not found: {p}")
    with p.open(newline="") as fh:
        rows = [r for r in csv.reader(line for line in fh if not line.lstrip().startswith("#")) if r]
    if not rows:
        raise InputError(f"resistance_table {p}: empty file")
    header = [h.strip() for h in rows[0]]
    speed_col = "speed_m_s" if "speed_m_s" in header else "speed_kmh" if "speed_kmh" in header else None
    if speed_col is None or "resistance_N" not in header:
        raise InputError(f"resistance_table {p}: header must name speed_m_s (or speed_kmh) and resistance_N, "
                         f"got {', '.join(header)}")
    iv, ir = header.index(speed_col), header.index("resistance_N")
    speeds, forces = [], []
    for k, row in enumerate(rows[1:], start=2):
        try:
            speeds.append(float(row[iv]) / (3.6 if speed_col == "speed_kmh" else 1.0))
            forces.append(float(row[ir]))
        except (ValueError, IndexError):
            raise InputError(f"resistance_table {p}, line {k}: expected two numbers, got {','.join(row)}") from None
    if len(speeds) < 2:
        raise InputError(f"resistance_table {p}: at least 2 rows needed, got {len(speeds)}")
    if speeds[0] <= 0 or any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
        raise InputError(f"resistance_table {p}: speeds must be positive and increasing")
    if any(not (f > 0 and math.isfinite(f)) for f in forces):
        raise InputError(f"resistance_table {p}: resistances must be positive numbers (N)")
    return ResistanceTable(tuple(speeds), tuple(forces), str(p))


# --- the immersed hull and its resistance: one model for the floating and the grounded hull ------------

@dataclass(frozen=True)
class ImmersedHull:
    """What the resistance model needs of the immersed part of the hull (SI): waterline length (for Rn and
    the transom's Froude number), beam, deepest draft, volume, wetted area, the section facing the flow
    A_x (bluff drag), the immersed transom area, and ``form``, the level floating hull whose regressions
    (1 + k1, C_A, the wave factor at its Froude number, bulb, appendages) serve every trim."""

    length_m: Any
    beam_m: Any
    draft_m: Any
    volume_m3: Any
    wetted_area_m2: Any
    section_area_m2: Any
    transom_area_m2: Any
    form: HullForm

    _FIELDS = ("length_m", "beam_m", "draft_m", "volume_m3", "wetted_area_m2", "section_area_m2", "transom_area_m2")

    @staticmethod
    def level(h: HullForm) -> ImmersedHull:
        """The level hull ``h`` itself: wetted area eq (12), the section C_M B T facing the flow."""
        return ImmersedHull(h.length_m, h.beam_m, h.draft_m, h.volume_m3, wetted_surface_m2(h),
                            h.midship_coefficient * h.beam_m * h.draft_m, h.transom_area_m2, h)

    @staticmethod
    def blend(a: ImmersedHull, b: ImmersedHull, w: Any) -> ImmersedHull:
        """(1 - w) a + w b field by field (``a``'s form)."""
        return dataclasses.replace(a, **{f: (1.0 - w) * getattr(a, f) + w * getattr(b, f)
                                         for f in ImmersedHull._FIELDS})

    @staticmethod
    def choose(condition: Any, a: ImmersedHull, b: ImmersedHull) -> ImmersedHull:
        """``a`` where ``condition`` else ``b``, field by field (``a``'s form)."""
        return dataclasses.replace(a, **{f: select(condition, getattr(a, f), getattr(b, f))
                                         for f in ImmersedHull._FIELDS})


def level_hull(vehicle: Any, options: Any) -> ImmersedHull:
    """The level floating hull: at the design draft (``water_draft = fixed``, the paper) or Archimedes'.

    Wetted area eq (12); the section facing the flow C_M B T; the transom area follows the draft.
    """
    mass = vehicle.hull_design_mass_kg if options.water_draft == "fixed" else vehicle.mass_kg
    return ImmersedHull.level(hull_afloat(vehicle, mass, transom_scales=True))


def hull_resistance(hull: ImmersedHull, speed: Any, vehicle: Any, options: Any) -> dict[str, Any]:
    """Calm-water resistance (N) of an immersed hull at ``speed`` (m/s), per ``options.water_resistance``.

    ``holtrop_mennen``: R_F (1 + k1) + R_APP + R_W + R_B + R_TR + R_A, the wave term rho g V times the level
    hull's wave factor; ``holtrop_bluff``: the viscous part R_F (1 + k1) + R_A + R_TR (+ R_APP) and the bluff
    drag 1/2 rho C_D A_x V^2 (``bluff_drag_coefficient``) instead of R_W and R_B; ``table``: the user's
    towing-tank curve at the design displacement, scaled by (rho V / m_design)^(2/3).
    ``transom = paper``: R_TR = 1/2 rho A_x V^2 (C_6 = 1 on the midship area). Also returns ``S`` and the
    validity outputs of the model used.
    """
    rho, nu, g = vehicle.water_density_kg_m3, vehicle.kinematic_viscosity_m2_s, vehicle.gravity_m_s2
    form = hull.form
    zero = 0.0 * speed
    names = ("R_F", "R_APP", "R_W", "R_B", "R_TR", "R_A", "R_bluff", "R_table")
    out: dict[str, Any] = dict.fromkeys(names, zero)
    ratios = hull_form_ratios(form, speed, g)
    if options.water_resistance == "table":
        table = load_resistance_table(options.resistance_table)
        scale = (rho * hull.volume_m3 / vehicle.hull_design_mass_kg) ** (2.0 / 3.0)
        out["R_table"] = table(speed) * scale
        out.update(outputs(TABLE_RANGES, {"V/V_max": speed / table.speed_range[1]}))
    else:
        terms = _holtrop_terms(hull, speed, rho, nu, g, "paper" if options.transom == "paper" else "holtrop",
                               options.holtrop_version)
        out.update({n: terms[n] for n in ("R_F", "R_APP", "R_TR", "R_A")})
        if options.water_resistance == "holtrop_mennen":
            out.update({n: terms[n] for n in ("R_W", "R_B")})
            out.update(outputs(HOLTROP_MENNEN_RANGES, ratios))
        else:
            out["R_bluff"] = bluff_drag(speed, hull.section_area_m2, vehicle.bluff_drag_coefficient, rho)
            out.update(outputs(BLUFF_RANGES, ratios))
    out["R_T"] = sum(out[n] for n in names)
    out["S"] = hull.wetted_area_m2
    return out
