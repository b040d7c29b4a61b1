"""Errors that the command line turns into one clear message and a non-zero exit."""


class SaltationError(Exception):
    """Base class: a failure the user can act on. `exit_code` is what the CLI returns."""

    exit_code = 1


class InputError(SaltationError, ValueError):
    """Bad input: names the offending field (e.g. ``grain.diameter``) and what is allowed."""

    exit_code = 2

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f"{field}: {message}")


class IntegrationError(SaltationError, RuntimeError):
    """The integrator could not finish a hop; the message says what to change."""

    exit_code = 3


class RunError(SaltationError, RuntimeError):
    """An external program (OpenFOAM, LIGGGHTS) failed; the message names its log file."""

    exit_code = 3
