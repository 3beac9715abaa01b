"""A small component with array variables, list parameters and hidden state, for the FMU tests.

Rotates n body-frame vectors to the ground frame about z by ``angle_deg`` (each scaled by its
weight), and outputs the input of two steps before from a delay line kept in a plain attribute
(not a variable): an FMU state that held only the variables would lose it.
"""
import math

import numpy as np

from cosim import Component, Variable
from cosim.schema import Field


class Rotate(Component):
    params_schema = {
        "n": Field(int, minimum=1, doc="number of vectors"),
        "angle_deg": Field(float, doc="rotation about z"),
        "weights": Field(list, doc="scale of each vector, length n"),
    }

    def setup(self, params):
        n = params["n"]
        return [
            Variable("v_b", "input", "m/s", (n, 3), doc="vectors in B [vector, xyz]"),
            Variable("gain", "parameter", "1", start=1.0, doc="overall scale"),
            Variable("v_g", "output", "m/s", (n, 3), doc="rotated vectors in G [vector, xyz]"),
            Variable("v_delayed", "output", "m/s", (n, 3), doc="v_b two steps before"),
            Variable("steps", "local", "1", doc="steps taken"),
        ]

    def initialize(self, t0):
        self._line = [np.zeros_like(self["v_b"]), np.zeros_like(self["v_b"])]
        self._update()

    def _update(self):
        a = math.radians(self.params["angle_deg"])
        rot = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0],
                        [0.0, 0.0, 1.0]])
        w = np.asarray(self.params["weights"], dtype=float)[:, None]
        self["v_g"] = float(self["gain"]) * w * (self["v_b"] @ rot.T)

    def step(self, t, dt):
        self["v_delayed"] = self._line.pop(0)
        self._line.append(self["v_b"].copy())
        self["steps"] = self["steps"] + 1
        self._update()


class Source(Component):
    """Vectors that change with time: v[i, k] = sin(omega t + i + k)."""

    params_schema = {"n": Field(int, minimum=1), "omega": Field(float)}

    def setup(self, params):
        return [Variable("v", "output", "m/s", (params["n"], 3))]

    def _update(self, t):
        i, k = np.indices(self["v"].shape)
        self["v"] = np.sin(self.params["omega"] * t + i + k)

    def initialize(self, t0):
        self._update(t0)

    def step(self, t, dt):
        self._update(t + dt)
