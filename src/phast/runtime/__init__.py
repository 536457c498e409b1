"""The closed loop: the input and safety stages, the loop, trials, observers, pacing.

:func:`run_trial` runs a :class:`TrialConfig` and returns a :class:`TrialResult`;
:func:`~phast.runtime.loop.run_loop` is the loop itself; :class:`Observer` is what watches a
trial (recorders, traces, live views: :mod:`phast.observers`).
"""

from phast.runtime.clock import FastClock, RealTimeClock
from phast.runtime.config import TrialConfig
from phast.runtime.input_stage import InputStage
from phast.runtime.loop import LoopEnd, run_loop
from phast.runtime.observer import Observer, RunningTrial
from phast.runtime.result import TrialResult
from phast.runtime.safety import SafetyStage
from phast.runtime.trial import (
    MAX_DURATION_S,
    MAX_RATE_HZ,
    TrialError,
    check_duration_s,
    check_rate_hz,
    run_trial,
)

__all__ = [
    "MAX_DURATION_S",
    "MAX_RATE_HZ",
    "FastClock",
    "InputStage",
    "LoopEnd",
    "Observer",
    "RealTimeClock",
    "RunningTrial",
    "SafetyStage",
    "TrialConfig",
    "TrialError",
    "TrialResult",
    "check_duration_s",
    "check_rate_hz",
    "run_loop",
    "run_trial",
]
