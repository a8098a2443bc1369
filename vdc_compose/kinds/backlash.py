"""The adaptive smooth backlash inverse of a geared actuator (P-II section 5): its schema model."""

from __future__ import annotations

from pydantic import Field, model_validator

from vdc_compose.variant.schema import Adaptation, Model, NonNegative, Positive, Real


class BacklashInverse(Model):
    """Adaptive smooth backlash inverse of a geared actuator (P-II section 5).

    ``v_bc = Y_bc(udot_tr) theta_bc``, ``theta_bc = [1/m, c_r, c_l]`` (P-II eq. 55), and the
    required joint velocity of P-II eq. 62 with the smooth switches of eqs. 52 and 54.
    """

    inverse_slope: Positive = Field(1.0, description="1/m, initial estimate [1]")
    right_offset: Real = Field(0.0, description="c_r, initial estimate [rad]")
    left_offset: Real = Field(0.0, description="c_l, initial estimate [rad]")
    lower: tuple[Real, Real, Real] = Field((0.9, 0.0, -0.01), description="bounds of [1/m, c_r, c_l]")
    upper: tuple[Real, Real, Real] = Field((1.1, 0.01, 0.0), description="bounds of [1/m, c_r, c_l]")
    switch_width: Positive = Field(0.005, description="c of eta_c(x) = (tanh((x - x_o)/c) + 1)/2 [rad/s]")
    switch_offset: NonNegative = Field(0.0005, description="x_o of eta_c [rad/s]")
    selective_gain: Positive = Field(1000.0, description="c_s of eta_s(x) = 1 - tanh(c_s |x|) [1/rad]")
    jump_gain: Positive = Field(0.05, description="c_k, boundary gain of the jump between c_l and c_r [rad/s]")
    adaptation: Adaptation = Adaptation(enabled=True)

    @model_validator(mode="after")
    def _bounds(self) -> BacklashInverse:
        for i, name in enumerate(("1/m", "c_r", "c_l")):
            if not self.lower[i] < self.upper[i]:
                raise ValueError(f"backlash bounds inverted for {name}: lower {self.lower[i]} >= upper {self.upper[i]}")
        initial = (self.inverse_slope, self.right_offset, self.left_offset)
        for i, name in enumerate(("1/m", "c_r", "c_l")):
            if not self.lower[i] <= initial[i] <= self.upper[i]:
                raise ValueError(f"initial {name} = {initial[i]} lies outside its bounds "
                                 f"[{self.lower[i]}, {self.upper[i]}]")  # fmt: skip
        return self
