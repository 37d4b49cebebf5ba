"""Errors raised by rbh.

Every problem with what a user gave rbh is an :class:`InputError`: it names
the field, the value and what was expected, in one line, so that the CLI can
print it and exit with code 2.  The field is what the user wrote: a dotted
configuration key (``support.thickness``) or the name of a Python parameter
(``weight``, ``params[k_pu]``); the command line maps parameter names to its
options (``--weight``, ``--params k_pu``) when it prints the error.  An
expectation that points to another parameter names it in backquotes
(``"... or `amplitude` for the vibration"``); the command line prints that
parameter's option there (``--amplitude``).  Library text never names a
command-line option itself.

Warnings are :class:`RbhWarning` and, by kind, one of its subclasses, so that
a user can filter one kind::

    warnings.simplefilter("ignore", rbh.errors.ValidityWarning)
    warnings.simplefilter("error", rbh.errors.NumericalWarning)
"""

from __future__ import annotations

import reprlib

__all__ = ["DataWarning", "InputError", "ModelWarning", "NumericalWarning", "RbhWarning", "ValidityWarning"]

#: how a value is echoed in a message: one line, whatever was given (a 100 000-character
#: string or a 3 000-deep list is shortened, never echoed whole or recursed into)
_ECHO = reprlib.Repr()
_ECHO.maxstring = _ECHO.maxother = 120
_ECHO.maxlevel = 3
_ECHO.maxlist = _ECHO.maxtuple = _ECHO.maxdict = 12


class InputError(ValueError):
    """Bad input: a field, the value given and what was expected.

    Parameters
    ----------
    field : str
        Dotted name of the offending entry, e.g. ``"support.thickness"``.
    value : object
        The value that was given.
    expected : str
        What would have been accepted, e.g. ``"a length > 0 (e.g. '2 mm')"``.
    """

    def __init__(self, field: str, value: object, expected: str):
        self.field = field
        self.value = value
        self.expected = expected
        field = _ECHO.repr(field)[1:-1] if len(str(field)) > 200 else field
        super().__init__(f"{field}: got {_ECHO.repr(value)}, expected {expected}")


class RbhWarning(UserWarning):
    """A result was computed, but something about it needs the user's attention (base of rbh's warnings)."""


class ValidityWarning(RbhWarning):
    """Outside the validity of a model or law (a strain, a contact pressure, a material table's range)."""


class ModelWarning(RbhWarning):
    """The model as configured is not what it may seem (a section read but unused, a law a model cannot carry,
    an unstable system)."""


class NumericalWarning(RbhWarning):
    """A numerical method did less than asked (not converged, a continuation stopped, a root lost)."""


class DataWarning(RbhWarning):
    """Measured data are poor or were trimmed (few averages, frequencies without signal, a header mismatch)."""
