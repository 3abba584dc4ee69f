"""The scenario's trajectory kinds: the paper's extend-retract motion, waypoints of the arm, and named segments
of every axis (the four-axis machine's lift and hand too), whose names spec windows can use.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from .validation import KeyedError, Strict, check_unique_names, register_union_tags

__all__ = ["ExtendRetractCfg", "WaypointsCfg", "SegmentsCfg", "SegmentCfg", "JointPoint", "PolarPoint"]

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Duration = Annotated[float, Field(gt=0, le=1.0e4, allow_inf_nan=False)]
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=64)]


class ExtendRetractCfg(Strict):
    """The paper's motion along a straight line: extend over move_s, dwell, retract, dwell."""

    kind: Literal["extend_retract"] = Field(description="the paper's motion: extend, dwell, retract, dwell")
    alpha_retracted_deg: Annotated[float, Field(ge=0, lt=180)] = Field(
        70.0, description="half the angle between the links when retracted (70 deg: R = 0.455 m)"
    )
    alpha_extended_deg: Annotated[float, Field(ge=0, lt=180)] = Field(
        0.0, description="the same, extended (0 deg: R = 0.85 m)"
    )
    phi_deg: Finite = Field(180.0, description="direction of the straight line the load travels")
    move_s: Annotated[float, Field(gt=0, le=1.0e4, allow_inf_nan=False)] = Field(
        0.9, description="duration of each move"
    )
    dwell_s: Annotated[float, Field(ge=0, le=1.0e4, allow_inf_nan=False)] = Field(
        0.5, description="standstill after each move"
    )


class JointPoint(Strict):
    """A waypoint in joint angles."""

    t: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(description="time of the waypoint")
    theta1_deg: Finite = Field(description="upper arm angle (absolute)")
    theta2_deg: Finite = Field(description="forearm angle (absolute)")


class PolarPoint(Strict):
    """A waypoint as the load's polar position."""

    t: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(description="time of the waypoint")
    R: PosFloat = Field(description="load radius from the shoulder [m]")
    phi_deg: Finite = Field(description="direction of the load from the shoulder")


class WaypointsCfg(Strict):
    """Poses at given times, joined by smooth S9 moves; held before the first and after the last."""

    kind: Literal["waypoints"] = Field(description="poses at given times joined by smooth moves")
    points: Annotated[list[JointPoint | PolarPoint], Field(min_length=1)] = Field(
        description="the waypoints, joint {t, theta1_deg, theta2_deg} or polar {t, R, phi_deg}, in increasing t"
    )

    @model_validator(mode="after")
    def _increasing(self):
        for i in range(1, len(self.points)):
            if not self.points[i].t > self.points[i - 1].t:
                raise KeyedError(f"points[{i}].t", f"{self.points[i].t} must be greater than the previous time")
        return self


class ArmTarget(Strict):
    """Where the arm is: joint angles, or the load's polar position (not both)."""

    theta1_deg: Finite | None = Field(None, description="upper arm angle (absolute)")
    theta2_deg: Finite | None = Field(None, description="forearm angle (absolute)")
    R: PosFloat | None = Field(None, description="load radius from the shoulder [m] (with phi_deg)")
    phi_deg: Finite | None = Field(None, description="direction of the load from the shoulder (with R)")

    @model_validator(mode="after")
    def _one_form(self):
        joint = (self.theta1_deg is not None, self.theta2_deg is not None)
        polar = (self.R is not None, self.phi_deg is not None)
        if any(joint) and any(polar):
            raise KeyedError("R" if self.R is not None else "phi_deg", "give the arm as theta1_deg, theta2_deg or as "
                             "R, phi_deg, not both")  # fmt: skip
        for (a, b), (na, nb) in ((joint, ("theta1_deg", "theta2_deg")), (polar, ("R", "phi_deg"))):
            if a != b:
                raise KeyedError(nb if a else na, f"{na} and {nb} come together")
        return self

    @property
    def arm_given(self) -> bool:
        return self.theta1_deg is not None or self.R is not None


class StartCfg(ArmTarget):
    """Where every axis starts (the arm is required; the lift and the hand default to 0)."""

    z: Finite = Field(0.0, description="lift height [m] (four-axis plant)")
    psi_deg: Finite = Field(0.0, description="hand angle relative to the wrist housing (four-axis plant)")

    @model_validator(mode="after")
    def _arm(self):
        if not self.arm_given:
            raise KeyedError("R", "the start needs the arm: theta1_deg, theta2_deg or R, phi_deg")
        return self


class SegmentCfg(ArmTarget):
    """One named stretch of the motion: every axis given here moves to its target over the segment (one smooth
    S9 move), every other axis holds."""

    name: Name = Field(description="the segment's name (spec windows use it: window: {segment: NAME})")
    duration: Duration = Field(description="how long the segment lasts [s]")
    z: Finite | None = Field(None, description="the lift's height at the segment's end [m] (four-axis plant)")
    psi_deg: Finite | None = Field(None, description="the hand's angle at the segment's end (four-axis plant)")

    @property
    def moves(self) -> bool:
        """Whether the segment gives an axis a target (a move), rather than holding every axis (a dwell)."""
        return self.arm_given or self.z is not None or self.psi_deg is not None


class SegmentsCfg(Strict):
    """Named segments one after another from a start pose; the last pose is held to the end of the run."""

    kind: Literal["segments"] = Field(description="named segments of every axis's motion")
    start: StartCfg = Field(description="the pose at t = 0")
    segments: Annotated[list[SegmentCfg], Field(min_length=1, max_length=1000)] = Field(
        description="the segments in order: {name, duration, and the targets of the axes that move}"
    )
    time_scale: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] = Field(
        1.0, description="every segment that moves an axis lasts its duration times this, the dwells keep theirs "
        "(the cycle time as one number; spec windows follow their segments; the run's duration does not)"
    )

    @model_validator(mode="after")
    def _names(self):
        check_unique_names(self.segments, "segments", "each segment needs its own name")
        return self

    def seconds(self, seg: SegmentCfg) -> float:
        """How long ``seg`` lasts at this ``time_scale`` [s]."""
        return seg.duration * self.time_scale if seg.moves else seg.duration

    def spans(self) -> dict[str, tuple[float, float]]:
        """Each segment's ``(start, end)`` [s], at the ``time_scale``."""
        out, t = {}, 0.0
        for seg in self.segments:
            d = self.seconds(seg)
            out[seg.name] = (t, t + d)
            t += d
        return out

    @property
    def end_s(self) -> float:
        """When the last segment ends [s]: the cycle."""
        return sum(self.seconds(seg) for seg in self.segments)


register_union_tags("JointPoint", "PolarPoint")  # the two waypoint forms: alternatives, not keys of the file
