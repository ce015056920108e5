"""Errors that reach users: each names the bad value and what was expected."""


class OIError(ValueError):
    """Base class of the errors the command line turns into a one-line message and exit code 2."""


class ConfigError(OIError):
    """A configuration field, flag or preset has a value outside what it accepts."""


class MapError(OIError):
    """A map file or map name cannot be used (names the file and the field)."""


class CheckpointError(OIError):
    """A checkpoint or saved agent cannot be loaded (missing, of another agent, or malformed)."""


class UntrustedCodeError(ConfigError):
    """A file someone else may have written (a run folder's config.json, a sweep file) names code
    to import, and the user has not allowed it (``--trust-code``, ``trust_code=True``)."""
class DivergenceError(ConfigError):
    """Training diverged: learned values or choice probabilities became non-finite (NaN or
    infinite). The message names the setting to lower (a step size, usually)."""
