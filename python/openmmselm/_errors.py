"""The exception raised for bad input and unstable simulations."""
import openmm


class SELMError(openmm.OpenMMException, ValueError):
    """An OpenMMException raised by openmm-selm; also a ValueError, as it names a value out of its range."""
