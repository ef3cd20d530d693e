"""The project's exceptions. Misuse raises; expected failures come back as result statuses."""


class NicolDrakeError(Exception):
    """Base class of every error raised by nicol_drake."""


class InputError(NicolDrakeError, ValueError):
    """A caller passed a value of the wrong shape, type or range; the message names the field."""


class ConfigError(InputError):
    """A configuration (dataclass, YAML, JSON) has an unknown key or an invalid value."""


class FormatError(NicolDrakeError):
    """A file is corrupt, truncated or of an unknown format version."""


class SamplingError(NicolDrakeError, RuntimeError):
    """A sampler (scenes, side grasps) found nothing valid within its attempts: its settings
    probably ask for the impossible."""
