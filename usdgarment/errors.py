"""The project's error for bad input: the CLI turns it into exit status 2."""


class InputError(ValueError):
    """Bad input, named by the file and the prim path at fault.

    Parameters
    ----------
    message : what is wrong, in words a user can act on.
    file : the layer or file the input came from, if known.
    prim : the prim path at fault, if known.

    Example
    -------
    >>> error = InputError("the stroke crosses itself", file="a.usda", prim="/Sketch/hem")
    >>> str(error)
    'a.usda: /Sketch/hem: the stroke crosses itself'
    """

    def __init__(self, message: str, *, file: str | None = None, prim: str | None = None):
        self.message = message
        self.file = None if file is None else str(file)
        self.prim = None if prim is None else str(prim)
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ": ".join(p for p in (self.file, self.prim) if p)
        return f"{where}: {self.message}" if where else self.message

    def located(self, *, file: str | None = None, prim: str | None = None) -> "InputError":
        """The same error with a file and prim filled in where they were missing."""
        return InputError(self.message, file=self.file or file, prim=self.prim or prim)
