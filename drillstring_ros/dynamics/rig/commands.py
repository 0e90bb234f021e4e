"""The commands an operator gives the simulator and the rig state they set: top-drive speed
setpoint, WOB setpoint (hoisting.model hook_load), block velocity (hoisting.model block), the
hook load, and the formation layer the hole bottom is in (a mixin of ``Simulator``, over its
state vector)."""

from __future__ import annotations

from drillstring_ros.dynamics.rig.drawworks import checked_wob_setpoint
from drillstring_ros.dynamics.rig.hoisting import block_command_problem, line_force
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.stages import AXIAL
from drillstring_ros.stream import speed_refusal


class RigCommands:
    """The operator's side of ``Simulator`` (its ``state``, limits and laws)."""

    def set_setpoint(self, speed: float) -> None:
        """Top-drive speed setpoint (rad/s); ValueError (the reason) when ``stream.speed_refusal``
        refuses it (not finite, negative or above max_top_speed)."""
        if reason := speed_refusal(speed, self.max_top_speed):
            raise ValueError(reason)
        self.state.slots[slot.SETPOINT] = float(speed)

    def set_wob_setpoint(self, wob: float) -> None:
        """WOB setpoint (N): the hook load then follows buoyed weight - drag - ``wob`` at the
        drawworks rate limit. ValueError if not finite, negative, above ``operation.max_wob``
        or at or above the helical buckling load of the bottom section (``buckling_wob``)."""
        if self._block:
            raise ValueError(
                'under hoisting.model block the WOB follows the travelling block: command the '
                'block on drawworks/block_cmd (m/s) or run the autodriller'
            )
        wob = checked_wob_setpoint(wob, self._operation.max_wob, self.buckling_wob)
        self.state.slots[slot.WOB_SETPOINT] = wob

    def set_block_velocity(self, velocity: float) -> None:
        """Block velocity command (m/s, positive lowers the string): the drawworks follows it
        within hoisting.max_block_accel. ValueError (hoisting.block_command_problem) if not
        finite, beyond hoisting.max_block_speed or under hoisting.model hook_load."""
        problem = block_command_problem(float(velocity), self.hoisting)
        if problem is not None:
            raise ValueError(problem)
        self.state.slots[slot.BLOCK_SETPOINT] = float(velocity)

    @property
    def wob_setpoint(self) -> float:
        """WOB setpoint, N."""
        return float(self.state.slots[slot.WOB_SETPOINT])

    @property
    def hook_load(self) -> float:
        """Hook load, N: of the static state (buoyed weight - drag - static WOB), plus the
        drill line's stretch beyond it under hoisting.model block."""
        return self.reduced.hook_load(float(self.state.slots[slot.STATIC_WOB])) + line_force(
            self.state.slots
        )

    def _hole_and_rop(self) -> tuple[float, float]:
        """The hole bottom's measured depth (m) and the bit's axial speed (m/s) now."""
        rop = float(self.reduced.bit_modes[:, AXIAL] @ self.state.v)
        return float(self.state.slots[slot.HOLE]) + self._depth_offset, rop

    def _layer_steps(self, most: int, dt: float) -> int:
        """Steps of ``dt`` (s), at most ``most``, in which the hole bottom cannot reach the next
        layer top (``formation.LayerLaws.safe_steps``); ``most`` without layers."""
        if not self._layers.tops:
            return most
        return self._layers.safe_steps(*self._hole_and_rop(), dt, most)

    def _update_layer(self) -> None:
        """Drill on in the layer of the hole bottom now (nothing to do without layers)."""
        if self._layers.tops:
            self._enter_layer(self._layers.index_at(self._hole_and_rop()[0]))

    def _enter_layer(self, index: int) -> None:
        """Drill on with the bit-rock law of formation layer ``index`` (formation.LayerLaws)."""
        self.law = self._layers.laws[index]
        self.layer = self._layers.names[index]
