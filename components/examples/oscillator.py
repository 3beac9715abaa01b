"""A mass, a spring-damper, a PD controller, a first-order lag and a gain.

Split across components, a mass on a spring is a linear ODE with a closed-form solution, which
is what the master algorithm is checked against (tests/cosim/test_master.py). Each component
integrates its own part exactly for inputs held constant over a step (zero-order hold), so the
only error is the coupling error of the co-simulation, which falls as O(dt).
"""
from __future__ import annotations

import math

from cosim import Component, Variable
from cosim.schema import Field


class Mass(Component):
    """A point mass on a line: m x'' = F. Exact for a force held over the step."""

    params_schema = {
        "mass": Field(float, unit="kg", positive=True, doc="mass"),
        "x0": Field(float, unit="m", default=0.0, doc="initial position"),
        "v0": Field(float, unit="m/s", default=0.0, doc="initial velocity"),
    }

    def setup(self, params):
        return [
            Variable("force", "input", "N", doc="sum of the forces on the mass"),
            Variable("x", "output", "m", group="state", summary=True, start=params.get("x0", 0.0)),
            Variable("v", "output", "m/s", group="state", summary=True, start=params.get("v0", 0.0)),
        ]

    def step(self, t, dt):
        a = float(self["force"]) / self.params["mass"]
        x, v = float(self["x"]), float(self["v"])
        self["x"] = x + v * dt + 0.5 * a * dt * dt
        self["v"] = v + a * dt


class SpringDamper(Component):
    """A spring and damper to ground: F = -k x - c v (direct feedthrough, no state)."""

    params_schema = {
        "stiffness": Field(float, unit="N/m", minimum=0.0, doc="spring stiffness k"),
        "damping": Field(float, unit="N s/m", default=0.0, minimum=0.0, doc="damping c"),
    }

    def setup(self, params):
        return [
            Variable("x", "input", "m"), Variable("v", "input", "m/s"),
            Variable("force", "output", "N", group="force", summary=True),
        ]

    def _update(self):
        p = self.params
        self["force"] = -p["stiffness"] * self["x"] - p.get("damping", 0.0) * self["v"]

    def initialize(self, t0):
        self._update()

    def step(self, t, dt):
        self._update()


class PDController(Component):
    """Drives a position to a set-point: F = kp (x_ref - x) - kd v."""

    params_schema = {
        "kp": Field(float, unit="N/m", minimum=0.0, doc="proportional gain"),
        "kd": Field(float, unit="N s/m", default=0.0, minimum=0.0, doc="derivative gain"),
        "x_ref": Field(float, unit="m", default=0.0, doc="set-point"),
    }

    def setup(self, params):
        return [
            Variable("x", "input", "m"), Variable("v", "input", "m/s"),
            Variable("force", "output", "N", group="command", summary=True),
        ]

    def _update(self):
        p = self.params
        self["force"] = p["kp"] * (p.get("x_ref", 0.0) - self["x"]) - p.get("kd", 0.0) * self["v"]

    def initialize(self, t0):
        self._update()

    def step(self, t, dt):
        self._update()


class FirstOrder(Component):
    """First-order lag tau y' = K u - y, integrated exactly for u held over the step."""

    params_schema = {
        "tau": Field(float, unit="s", positive=True, doc="time constant"),
        "gain": Field(float, default=1.0, doc="static gain K"),
        "y0": Field(float, default=0.0, doc="initial output"),
    }

    def setup(self, params):
        return [Variable("u", "input", "1"),
                Variable("y", "output", "1", summary=True, start=params.get("y0", 0.0))]

    def step(self, t, dt):
        target = self.params.get("gain", 1.0) * float(self["u"])
        decay = math.exp(-dt / self.params["tau"])
        self["y"] = target + (float(self["y"]) - target) * decay


class Gain(Component):
    """y = k u, direct feedthrough."""

    params_schema = {"k": Field(float, doc="gain")}

    def setup(self, params):
        return [Variable("u", "input", "1"), Variable("y", "output", "1", summary=True)]

    def initialize(self, t0):
        self["y"] = self.params["k"] * self["u"]

    def step(self, t, dt):
        self["y"] = self.params["k"] * self["u"]
