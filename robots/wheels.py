"""Wheels of a mobile base and their rolling / sliding constraint rows (Siegwart & Nourbakhsh §3.2).

Every wheel sits at polar position (``alpha`` rad, ``l`` m) in the robot frame {R}; ``beta`` (rad) is
the angle of the wheel plane relative to the chassis line from the robot centre to the wheel, as in
Siegwart Fig. 3.4.  A row ``a`` of a constraint acts on the robot-frame twist
``xi_R = R(theta) xi_I = [x_dot, y_dot, theta_dot]`` (m/s, m/s, rad/s).

Constraints per wheel type (Siegwart eqs. 3.12-3.21):

* fixed / steered standard: rolling ``[sin(a+b), -cos(a+b), -l cos b] xi_R = r phi_dot``,
  sliding ``[cos(a+b), sin(a+b), l sin b] xi_R = 0``; steered wheels have ``beta = beta(t)``.
* castor (offset ``d``): rolling as above; sliding ``[cos(a+b), sin(a+b), d + l sin b] xi_R + d beta_dot = 0``
  is always satisfiable through ``beta_dot``, so it constrains nothing.
* Swedish (roller angle ``gamma``): ``[sin(a+b+g), -cos(a+b+g), -l cos(b+g)] xi_R = r phi_dot cos g``;
  the "90° Swedish wheel" (rollers perpendicular to the main axle) is ``gamma = 0``, the 45° (mecanum)
  wheel ``gamma = ±pi/4``.  When ``cos gamma = 0`` the rollers spin about the main axle: the row becomes a
  sliding constraint and the wheel speed is no longer determined by the motion.
* spherical: no constraint (the rolling direction follows the motion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

_DEGENERATE_COS = 1e-9


class WheelType(StrEnum):
    FIXED = "fixed"
    STEERED = "steered"
    CASTOR = "castor"
    SWEDISH = "swedish"
    SPHERICAL = "spherical"


@dataclass(frozen=True)
class Wheel:
    """One wheel. Angles in rad, lengths in m.

    ``beta`` is the current steering angle for steered/castor/spherical wheels (the degree
    computations choose their own coordinated steering angles). ``d`` is the castor offset.
    """

    type: WheelType
    alpha: float
    l: float
    beta: float = 0.0
    r: float = 0.1
    gamma: float = 0.0
    d: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.type, WheelType):
            object.__setattr__(self, "type", WheelType(self.type))
        if self.r <= 0:
            raise ValueError(f"wheel radius must be > 0 m, got {self.r}")
        if self.l < 0:
            raise ValueError(f"wheel distance l must be >= 0 m, got {self.l}")
        if self.type == WheelType.CASTOR and self.d <= 0:
            raise ValueError(f"a castor wheel needs an offset d > 0 m, got {self.d}")

    @property
    def steerable(self) -> bool:
        """True for wheels whose ``beta`` is actively controlled (steered standard wheels)."""
        return self.type == WheelType.STEERED

    @property
    def driven(self) -> bool:
        """True when the wheel speed is determined by the robot motion and can be actuated."""
        if self.type == WheelType.SWEDISH:
            return abs(math.cos(self.gamma)) > _DEGENERATE_COS
        return self.type in (WheelType.FIXED, WheelType.STEERED)

    def rolling_row(self, beta: float | None = None) -> np.ndarray:
        """(3,) row ``a`` with ``a @ xi_R = rolling_gain * phi_dot``."""
        b = self.beta if beta is None else beta
        a, l = self.alpha, self.l
        g = self.gamma if self.type == WheelType.SWEDISH else 0.0
        return np.array([math.sin(a + b + g), -math.cos(a + b + g), -l * math.cos(b + g)])

    @property
    def rolling_gain(self) -> float:
        """Right-hand-side factor of the rolling constraint: ``r`` (``r cos gamma`` for Swedish)."""
        return self.r * math.cos(self.gamma) if self.type == WheelType.SWEDISH else self.r

    def sliding_row(self, beta: float | None = None) -> np.ndarray | None:
        """(3,) row ``c`` with ``c @ xi_R = 0``, or None when the wheel imposes no sliding constraint."""
        b = self.beta if beta is None else beta
        a, l = self.alpha, self.l
        if self.type in (WheelType.FIXED, WheelType.STEERED):
            return np.array([math.cos(a + b), math.sin(a + b), l * math.sin(b)])
        if self.type == WheelType.SWEDISH and not self.driven:
            return self.rolling_row(b)
        return None


def fixed_wheel(alpha: float, l: float, beta: float, r: float = 0.1) -> Wheel:
    return Wheel(WheelType.FIXED, alpha, l, beta, r)


def steered_wheel(alpha: float, l: float, beta: float = 0.0, r: float = 0.1) -> Wheel:
    return Wheel(WheelType.STEERED, alpha, l, beta, r)


def castor_wheel(alpha: float, l: float, d: float, beta: float = 0.0, r: float = 0.05) -> Wheel:
    return Wheel(WheelType.CASTOR, alpha, l, beta, r, d=d)


def swedish_wheel(alpha: float, l: float, beta: float, gamma: float, r: float = 0.1) -> Wheel:
    return Wheel(WheelType.SWEDISH, alpha, l, beta, r, gamma=gamma)


def spherical_wheel(alpha: float, l: float, r: float = 0.05) -> Wheel:
    return Wheel(WheelType.SPHERICAL, alpha, l, 0.0, r)
