"""Domain exceptions of the core."""


class ConfigError(ValueError):
    """A parameter file or value is wrong; the message names the field, the value and what is
    allowed."""


class SimulationEnded(RuntimeError):
    """The simulated run cannot go on (crash, non-finite state, ...); ``reason`` says why."""

    def __init__(self, reason: str, t: float):
        super().__init__(f"simulation ended at t={t:.3f} s: {reason}")
        self.reason = reason
        self.t = t
