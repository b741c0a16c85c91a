"""Holtrop-Mennen calm-water resistance, eqs (8)-(21) of the paper (Holtrop & Mennen 1982/1984).

All functions take floats or CasADi symbols. The hull-form constants (c1, c5, c7, c15, c16, m1,
lambda, i_E, L_R) depend only on the geometry, so they may be symbolic too (the draft follows the
mass). SI units throughout: lengths m, areas m2, volumes m3, speeds m/s, forces N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from .smooth import select, smax, smin


def ittc57_cf(reynolds: Any) -> Any:
    """ITTC-1957 model-ship correlation line C_F = 0.075 / (log10 Rn - 2)^2 (Rn floored at 1e4)."""
    rn = smax(reynolds, 1.0e4, 1.0e3)
    return 0.075 / (ca.log10(rn) - 2.0) ** 2


@dataclass(frozen=True)
class HullForm:
    """Geometry of an immersed hull: L_WL, B, T (m), displaced volume (m3) and form coefficients."""

    length_m: Any
    beam_m: Any
    draft_m: Any
    volume_m3: Any
    midship_coefficient: Any
    waterplane_coefficient: Any
    lcb_percent: Any = 0.0
    stern_shape_coefficient: Any = 0.0
    transom_area_m2: Any = 0.0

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


def wetted_surface_m2(h: HullForm, bulb_area_m2: float = 0.0) -> Any:
    """Wetted surface of the bare hull, eq (12) (Holtrop-Mennen)."""
    cb = h.block_coefficient
    return h.length_m * (2.0 * h.draft_m + h.beam_m) * ca.sqrt(h.midship_coefficient) * (
        0.4530 + 0.4425 * cb - 0.2862 * h.midship_coefficient - 0.003467 * h.beam_m / h.draft_m
        + 0.3696 * h.waterplane_coefficient
    ) + 2.38 * bulb_area_m2 / cb


def form_factor(h: HullForm) -> Any:
    """Form factor 1 + k1 of the bare hull (Holtrop 1984 regression)."""
    cp = h.prismatic_coefficient
    c14 = 1.0 + 0.011 * h.stern_shape_coefficient
    L = h.length_m
    return 0.93 + 0.487118 * c14 * (h.beam_m / L) ** 1.06806 * (h.draft_m / L) ** 0.46106 * (
        L / h.run_length_m
    ) ** 0.121563 * (L**3 / h.volume_m3) ** 0.36486 * (1.0 - cp) ** -0.604247


def _c7(h: HullForm) -> Any:
    bl = h.beam_m / h.length_m
    return select(bl < 0.11, 0.229577 * bl ** (1.0 / 3.0), select(bl < 0.25, bl, 0.5 - 0.0625 / bl))


def entrance_angle_deg(h: HullForm) -> Any:
    """Half angle of entrance i_E (deg), Holtrop 1984."""
    L, B = h.length_m, h.beam_m
    cp = h.prismatic_coefficient
    return 1.0 + 89.0 * ca.exp(
        -((L / B) ** 0.80856) * (1.0 - h.waterplane_coefficient) ** 0.30484
        * (1.0 - cp - 0.0225 * h.lcb_percent) ** 0.6367 * (h.run_length_m / B) ** 0.34574
        * (100.0 * h.volume_m3 / L**3) ** 0.16302
    )


def wave_speed_factor(h: HullForm, froude: Any) -> Any:
    """Wave resistance per unit displaced weight, R_W / (rho g volume), Holtrop-Mennen 1984.

    ``c1 c2 c5 exp(m1 Fn^d + m4 cos(lambda Fn^-2))`` for Fn <= 0.4, the high-speed branch
    (c17, m3) for Fn >= 0.55 and the linear blend between them. No bulb (c2 = 1).
    Fn is floored at 0.02, where the factor is already below 1e-20.
    """
    L, B, T, vol = h.length_m, h.beam_m, h.draft_m, h.volume_m3
    cp = h.prismatic_coefficient
    fn = smax(froude, 0.02, 1e-3)
    c2 = 1.0
    c5 = 1.0 - 0.8 * h.transom_area_m2 / (B * T * h.midship_coefficient)
    c1 = 2223105.0 * _c7(h) ** 3.78613 * (T / B) ** 1.07961 * (90.0 - entrance_angle_deg(h)) ** -1.37565
    c16 = select(cp < 0.8, 8.07981 * cp - 13.8673 * cp**2 + 6.984388 * cp**3, 1.73014 - 0.7067 * cp)
    m1 = 0.0140407 * L / T - 1.75254 * vol ** (1.0 / 3.0) / L - 4.79323 * B / L - c16
    slender = L**3 / vol
    c15 = select(slender < 512.0, -1.69385,
                 select(slender > 1726.91, 0.0, -1.69385 + (L / vol ** (1.0 / 3.0) - 8.0) / 2.36))
    m4 = c15 * 0.4 * ca.exp(-0.034 * fn**-3.29)
    lam = select(L / B < 12.0, 1.446 * cp - 0.03 * L / B, 1.446 * cp - 0.36)
    d = -0.9
    low = c1 * c2 * c5 * ca.exp(m1 * fn**d + m4 * ca.cos(lam * fn**-2))
    c17 = 6919.3 * h.midship_coefficient**-1.3346 * (vol / L**3) ** 2.00977 * smax(L / B - 2.0, 1e-6) ** 1.40692
    m3 = -7.2035 * (B / L) ** 0.326869 * (T / B) ** 0.605375
    high = c17 * c2 * c5 * ca.exp(m3 * fn**d + m4 * ca.cos(lam * fn**-2))
    blend = low + (10.0 * fn - 4.0) * (high - low) / 1.5
    return select(fn <= 0.4, low, select(fn >= 0.55, high, blend))


def transom_c6(speed: Any, transom_area_m2: Any, beam_m: Any, waterplane_coefficient: Any) -> Any:
    """Holtrop-Mennen transom coefficient c6 = 0.2 (1 - 0.2 F_nT), 0 for F_nT >= 5 (continuous)."""
    area = smax(transom_area_m2, 1e-9)
    fnt = speed / ca.sqrt(2.0 * 9.81 * area / (beam_m + beam_m * waterplane_coefficient))
    return 0.2 * smax(1.0 - 0.2 * fnt, 0.0)


def correlation_allowance(length_m: Any, block_coefficient: Any, draft_fwd_m: Any) -> Any:
    """Model-ship correlation allowance C_A (Holtrop-Mennen, no bulb)."""
    c4 = smin(draft_fwd_m / length_m, 0.04)
    return (0.006 * (length_m + 100.0) ** -0.16 - 0.00205
            + 0.003 * ca.sqrt(length_m / 7.5) * block_coefficient**4 * (0.04 - c4))


def froude_number(speed: Any, length_m: Any, gravity: float = 9.81) -> Any:
    """Fn = V / sqrt(g L)."""
    return speed / ca.sqrt(gravity * length_m)


def holtrop_mennen(h: HullForm, speed: Any, rho: Any, nu: Any, gravity: Any = 9.81,
                   transom: str = "holtrop") -> dict[str, Any]:
    """Components of the calm-water resistance (N) of a hull at ``speed`` (m/s), eq (9).

    ``transom="holtrop"``: R_TR = 1/2 rho V^2 A_T c6 (standard); ``"paper"``: C_6 = 1 on the
    midship area C_M B T, as the paper's transition constants (eq 25, 850.5 d V^2) have it.
    Returns ``R_F`` (with form factor), ``R_W``, ``R_TR``, ``R_A`` and ``R_T``, plus ``S`` and ``C_F``.
    """
    v2 = speed**2
    S = wetted_surface_m2(h)
    cf = ittc57_cf(speed * h.length_m / nu)
    rf = 0.5 * rho * v2 * S * cf * form_factor(h)
    rw = rho * gravity * h.volume_m3 * wave_speed_factor(h, froude_number(speed, h.length_m, gravity))
    if transom == "paper":
        rtr = 0.5 * rho * v2 * h.midship_coefficient * h.beam_m * h.draft_m
    elif transom == "holtrop":
        rtr = 0.5 * rho * v2 * h.transom_area_m2 * transom_c6(
            speed, h.transom_area_m2, h.beam_m, h.waterplane_coefficient)
    else:
        raise ValueError(f"transom must be 'holtrop' or 'paper', got {transom!r}")
    ra = 0.5 * rho * v2 * S * correlation_allowance(h.length_m, h.block_coefficient, h.draft_m)
    return {"R_F": rf, "R_W": rw, "R_TR": rtr, "R_A": ra, "R_T": rf + rw + rtr + ra, "S": S, "C_F": cf}


def hull_afloat(vehicle: Any, mass_kg: Any | None = None) -> HullForm:
    """The level, floating hull of a vehicle: draft from Archimedes with the vehicle's C_B."""
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    L, B, cb = vehicle.hull_waterline_length_m, vehicle.hull_beam_m, vehicle.block_coefficient
    volume = m / vehicle.water_density_kg_m3
    draft = volume / (L * B * cb)
    return HullForm(L, B, draft, volume, vehicle.midship_coefficient, vehicle.waterplane_coefficient,
                    vehicle.lcb_percent, vehicle.stern_shape_coefficient, vehicle.transom_area_m2)

