"""simbus — a Python controller on the simbus bus.

    import simbus

    class Hold(simbus.Controller):
        def name(self): return "hold"
        def step(self, obs): return simbus.Command(elevator_rad=-0.02, throttle=0.8), []

    raise SystemExit(simbus.main(Hold()))

`simbus.main` reads the run from the environment a launcher sets
(`simbus run SCENARIO --controller-cmd "python3 hold.py"`), answers every tick of the plant
until the run ends, and resumes from the plant's checkpoint when restarted.
"""

from .bus import Options, main, run, schedule_text
from .controller import Command, Controller, Reader, Writer, check_declaration
from .wire import Observation

__all__ = ["Command", "Controller", "Observation", "Options", "Reader", "Writer", "check_declaration", "main", "run", "schedule_text"]
