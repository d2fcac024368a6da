"""The one exception type for bad input."""


class GopiInputError(ValueError):
    """Bad user input: the message names the file or field and what was wrong with it."""

    def __init__(self, field: str, problem: str):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")
