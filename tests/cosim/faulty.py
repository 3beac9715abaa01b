"""Components that fail on purpose, for the fault-handling tests."""
import os
import time

from cosim import Component, Variable
from cosim.schema import Field


class Exploder(Component):
    """Counts steps; raises at ``fail_at``; emits NaN at ``nan_at``; sleeps ``sleep_s`` per step."""

    params_schema = {"fail_at": Field(int, default=-1), "nan_at": Field(int, default=-1),
                     "sleep_s": Field(float, unit="s", default=0.0),
                     "marker": Field(str, default="")}

    def setup(self, params):
        return [Variable("count", "output", "1", summary=True),
                Variable("signal", "output", "m", shape=(2,))]

    def step(self, t, dt):
        n = int(self["count"]) + 1
        if n == self.params.get("fail_at", -1):
            raise ZeroDivisionError("the blade fell off")
        self["count"] = n
        self["signal"] = [n * 1.0, float("nan") if n == self.params.get("nan_at", -1) else t]
        if self.params.get("sleep_s", 0.0):
            time.sleep(self.params["sleep_s"])
        marker = self.params.get("marker")
        if marker and n == 50:
            open(marker, "w").close()
