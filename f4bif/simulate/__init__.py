"""Time histories: control programs, feedback and actuators, single runs over solve_ivp, batch runs and basins."""

from f4bif.simulate.feedback import Actuator, Condition, ControlSystem, FeedbackLaw
from f4bif.simulate.integrate import SimEvent, SimulationOptions, SimulationResult, simulate
from f4bif.simulate.integrate_batch import BatchOptions, BatchResult, simulate_batch
from f4bif.simulate.programs import (Constant, ControlPrograms, Doublet, Program, Pulse, Ramp, Step, Sum,
                                     Table)

__all__ = ["Actuator", "BatchOptions", "BatchResult", "Condition", "Constant", "ControlPrograms", "ControlSystem",
           "Doublet", "FeedbackLaw", "Program", "Pulse", "Ramp", "SimEvent", "SimulationOptions",
           "SimulationResult", "Step", "Sum", "Table", "simulate", "simulate_batch"]
