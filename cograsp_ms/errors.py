"""Bad input, as opposed to a bug: every error of this kind carries one line naming the
file, field or argument at fault, and the CLI prints it and exits with code 2."""


class InputError(ValueError):
    """Base of SpecError, OutputError, ConfigError and CheckpointError."""
