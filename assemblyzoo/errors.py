"""The errors assemblyzoo raises; each names what was wrong and how to fix it."""


class AssemblyZooError(Exception):
    """Base class of every error assemblyzoo raises on purpose."""


class ScenarioError(AssemblyZooError, ValueError):
    """A scenario, cell or schedule is inconsistent (e.g. a hole no robot can reach)."""


class CellSchemaError(ScenarioError):
    """A user-supplied file failed schema validation; ``field`` is the JSON path at fault."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class InvalidActionError(AssemblyZooError, ValueError):
    """An environment received an action that is masked out in the current state."""


class UsageError(AssemblyZooError, ValueError):
    """Bad input to a command: an option value, a missing or malformed file, an unknown id,
    a mismatched resume. ``assemblyzoo.cli.main`` prints ``error: <message>`` (and
    ``hint: <hint>`` when given) and exits 2, without a traceback (``--debug`` shows it)."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        self.hint = hint
        super().__init__(message)


class CheckFailed(AssemblyZooError):
    """A check the user asked for found a problem (``verify``, a benchmark's own consistency
    check): the CLI prints ``error: <message>`` and exits 1."""
