"""ur_rtde stand-ins built inside an ``isolate.Host`` child (the constructors take what
ur_rtde's take), for the tests of the driver over a real pipe (tests/hal/test_hal_deadlines.py)."""

from hal_fakes import RecordingControl, RecordingReceive

_receive = None


class Receive(RecordingReceive):
    def __init__(self, host: str = "127.0.0.1", frequency: float = -1.0):
        global _receive
        super().__init__()
        _receive = self


class Control(RecordingControl):
    def __init__(self, host: str = "127.0.0.1", frequency: float = -1.0):
        super().__init__(_receive)
