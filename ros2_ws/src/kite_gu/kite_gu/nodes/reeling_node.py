"""reeling_node: torque reeling of the main drum (core/reeling.py) on the ROS graph.

Answers every ``/gu/drums`` message with ``/gu/main_drum_cmd`` of the same stamp: the torque
for the main drum's reel-out speed (``velocity[0]``), the load-cell force (``effort[0]``) and
the controller's output of the step before, taken from its stamped ``/controller/state``
(kite_gu.ros.previous_step): the phase, and in retraction the reel-in speed (the supervisor's
choice from the wind estimate; NaN: the requested ``control.reeling.retraction_speed``) scaled
by the reel-in scale (the overfly protection and the transition's ramp). Before the first
state: traction. In lockstep (parameter ``lockstep``, default ``use_sim_time``) the drums of a
step wait up to ``control.reeling.controller_wait_wall`` for that state, so a run is the same
run twice; a controller that stopped answering costs one such wait, then the newest state
received (and the latched ``/controller/phase`` if it came later: the controller's watchdog
publishes ``safe``) is used. The command is bounded and slew-rate limited by the core; a
malformed message is refused and answered with the last command (the drum is never handed a
NaN). ``/reeling/state`` carries the torque, the speed reference, the unbounded torque and the
mode (``mode_code``, into ``interface.REELING_MODES``), in frame ``gu``.

Speed (kite_gu.ros.fastmsg, the layouts in kite_gu.ros.codecs): ``/gu/drums`` and
``/controller/state`` are read from their raw bytes when they have the layout our nodes
publish; anything else is decoded in full and checked as before. The command and the state are
serialized templates (one per mode for the state) with the stamp and values patched in place,
published as bytes.

Start-up in lockstep: ``/gu/drums`` is subscribed once ``/gu/main_drum_cmd`` is matched to the
ground unit (a subscriber that publishes ``/gu/drums``), at most 10 s after start
(``connect.when_connected``): sim_node waits for this subscription, so the first commands
cannot be lost to discovery.
"""

from __future__ import annotations

import math
import sys
import time

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from kite_gu.core.reeling import Reeling, ReelingOutput
from kite_gu.ros import codecs, connect, fastmsg
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node
from kite_gu.ros.vocab import OK, WARN, Phase

_DRUMS = codecs.DRUMS_READER


class ReelingNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("reeling_node", itf.PARAM_SECTIONS["reeling_node"])
        self.declare_lockstep()
        self.reel = Reeling(self.params)
        self.phase = Phase.TRACTION
        self.pub_cmd = self.create_publisher(
            JointState, itf.relative(itf.MAIN_DRUM_CMD), itf.STREAM_QOS
        )
        self.pub_state = self.create_publisher(
            JointState, itf.relative(itf.REELING_STATE), itf.STREAM_QOS
        )
        # header.frame_id: this process as the command's source (sim_node arbitrates)
        self._cmd_wire = codecs.main_drum_cmd_wire(fastmsg.source_id(self.get_name()))
        self._state_wire = codecs.reeling_state_wire()  # frame gu, the mode as mode_code
        wait = self.params.control.reeling.controller_wait_wall if self.lockstep else 0.0
        self.follow = self.follow_controller(wait, lambda: self._queue and self._drain())
        self.reel_in_scale = 1.0
        self.reel_in_speed = math.nan  # until the supervisor says: the requested speed
        self._last_ns = -1  # stamp of the last drums taken [ns]
        self._prev_ns = -1  # stamp of the last drums answered [ns]
        self._queue: list[tuple] = []  # drums waiting for the controller's step before
        if self.lockstep:
            self.create_timer(0.005, self.guarded(self._drain), clock=self.steady)
        self.last: ReelingOutput | None = None
        # no drums for input_timeout_wall: WARN; the ground unit keeps the last (bounded) torque
        self.watch_input(itf.DRUMS, self.params.control.supervisor.input_timeout_wall)
        # in lockstep, the drums once the command reaches the ground unit
        self._start_timer = connect.when_connected(
            self, self.pub_cmd, itf.relative(itf.DRUMS), self._subscribe_inputs
        )

    def _subscribe_inputs(self) -> None:
        self.create_subscription(
            JointState,
            itf.relative(itf.DRUMS),
            self.guarded(self._on_drums),
            itf.STREAM_QOS,
            raw=True,
            qos_overriding_options=itf.SENSOR_QOS_OVERRIDES,
        )

    def on_params_changed(self, old, new) -> None:
        if new.control.reeling != old.control.reeling or new.main_drum != old.main_drum:
            last = self.reel.torque
            self.reel = Reeling(new)
            self.reel.torque = last  # keep slewing from the torque the drum has now

    def _on_drums(self, data: bytes) -> None:
        self.fed(itf.DRUMS)
        r = _DRUMS.read(data)
        if r is None:
            return self._on_drums_slow(data)
        sec, nsec, _, _, v, e = r
        self._answer(sec, nsec, sec + nsec * 1e-9, v[0], e[0])

    def _on_drums_slow(self, data: bytes) -> None:
        """Anything the fast reader does not take: the full decoder and the checks."""
        try:
            msg = deserialize_message(data, JointState)
        except Exception as exc:  # noqa: BLE001 - whatever the decoder refuses is malformed
            msg, why = None, f"cannot decode: {exc!r}"
        else:
            c = itf.check_joint_state(
                msg, itf.DRUM_NAMES, need_position=True, need_velocity=True, need_effort=True
            )
            if c.ok:
                stamp = msg.header.stamp
                return self._answer(stamp.sec, stamp.nanosec, c.t, c.velocity[0], c.effort[0])
            why = c.error
        self.count("rejected_drums")
        self.diag_message = f"rejected /gu/drums: {why}"
        torque = self.reel.torque if self.reel.torque == self.reel.torque else 0.0
        if msg is not None:
            self._send(msg.header.stamp.sec, msg.header.stamp.nanosec, torque)
        else:
            stamp = fastmsg.read_stamp(data)
            if stamp is not None:
                self._send(*stamp, torque)

    def _answer(self, sec: int, nsec: int, t: float, speed: float, force: float) -> None:
        """The drums stamped ``sec, nsec``: answered once the controller's step before is
        known (:meth:`_drain`)."""
        ns = sec * 1_000_000_000 + nsec
        if ns <= self._last_ns:
            # repeated or going backwards: the reeling's clock (ramps, slew) never runs back
            self.count("rejected_drums_not_newer")
            self.diag_message = "rejected /gu/drums whose stamp is not newer than the last"
            torque = self.reel.torque if self.reel.torque == self.reel.torque else 0.0
            return self._send(sec, nsec, torque)
        self._last_ns = ns
        if not (math.isfinite(speed) and math.isfinite(force)):
            self.count("drums_non_finite")
        self._queue.append((ns, sec, nsec, t, speed, force, time.monotonic()))
        self._drain()

    def _drain(self) -> None:
        """Answer the waiting drums whose controller step is known (or waited for long
        enough); a newer drums sample behind one ends its wait."""
        while self._queue:
            ns, sec, nsec, t, speed, force, ready = self._queue[0]
            step = self.follow.choose(
                ns, self._prev_ns, ready, time.monotonic(), force=len(self._queue) > 1
            )
            if step is None:
                return
            del self._queue[0]
            self._prev_ns = ns
            self.phase = step.phase
            self.reel_in_scale, self.reel_in_speed = step.reel_in_scale, step.reel_in_speed
            out = self.reel.update(
                t,
                step.phase.value,
                speed,
                force,
                step.reel_in_scale,
                step.reel_in_speed,
                step.reel_out_factor,
            )
            self.last = out
            self._send(sec, nsec, out.torque)
            values = codecs.reeling_state_values(out)
            self.pub_state.publish(self._state_wire.encode(*fastmsg.split_stamp(t), values))
            self.count("commands")

    def _send(self, sec: int, nsec: int, torque: float) -> None:
        value = float(torque) if math.isfinite(torque) else 0.0
        self.pub_cmd.publish(self._cmd_wire.encode(sec, nsec, (value,)))

    def on_input_lost(self, name: str, age: float) -> None:
        self.diag_level, self.diag_message = WARN, f"no {name} for {age:.2f} s (wall)"

    def on_input_back(self, name: str) -> None:
        self.diag_level, self.diag_message = OK, "ok"

    def diagnostic_values(self) -> dict:
        o = self.last
        if o is None:
            return {"phase": self.phase.value}
        return {
            "phase": self.phase.value,
            "mode": o.mode,
            "torque": o.torque,
            "speed_ref": o.speed_ref,
            "reel_in_speed": self.reel_in_speed,
            "reel_in_scale": self.reel_in_scale,
            "controller_waits_timed_out": self.follow.timeouts,
        }


def main(args: list[str] | None = None) -> int:
    return run_node(ReelingNode, args)


if __name__ == "__main__":
    sys.exit(main())
