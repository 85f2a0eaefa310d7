"""The one error a bad scenario raises."""


class ScenarioError(ValueError):
    """A bad scenario: the message is one line naming the key and the allowed range."""
