"""How a run stops short of its end (raised by :mod:`dropsph.loop`; kept apart from it, so that
the command line can name them without loading the numerical modules)."""


class NumericalFailure(RuntimeError):
    """A run stopped by a numerical failure; the message names the step, the time and the particles."""


class Interrupted(RuntimeError):
    """A run stopped by SIGTERM or SIGINT after a completed step, with a checkpoint of that step."""
