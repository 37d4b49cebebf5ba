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

A warning is reported at the user's line that called into rbh (their script,
test or notebook cell): rbh passes ``stacklevel=user_stacklevel()``.
"""

from __future__ import annotations

import os
import reprlib
import sys

__all__ = [
    "DataWarning",
    "InputError",
    "MISSING",
    "ModelWarning",
    "NumericalWarning",
    "RbhWarning",
    "ValidityWarning",
    "user_stacklevel",
]

#: how a value is echoed in a message: one line, whatever was given (a 100 000-character
#: string or a 3 000-deep list is shortened, never echoed whole or recursed into)
_ECHO = reprlib.Repr()
_ECHO.maxstring = _ECHO.maxother = 120
_ECHO.maxlevel = 3
_ECHO.maxlist = _ECHO.maxtuple = _ECHO.maxdict = 12


class _Missing:
    """The value of a field the user did not give (a required key or section that is absent)."""

    def __repr__(self):
        return "MISSING"

    def __reduce__(self):  # one object, also across processes (a sweep's workers)
        return "MISSING"


#: The ``value`` of an :class:`InputError` about a field that is absent: it reads "missing", not "got None".
MISSING = _Missing()


class InputError(ValueError):
    """Bad input: a field, the value given and what was expected.

    Parameters
    ----------
    field : str
        Dotted name of the offending entry, e.g. ``"support.thickness"``.
    value : object
        The value that was given, or :data:`MISSING` for a required field that is absent (the message
        then says ``field: missing, expected ...``).
    expected : str
        What would have been accepted, e.g. ``"a length > 0 (e.g. '2 mm')"``.
    """

    def __init__(self, field: str, value: object, expected: str):
        self.field = field
        self.value = value
        self.expected = expected
        field = _ECHO.repr(field)[1:-1] if len(str(field)) > 200 else field
        got = "missing" if value is MISSING else f"got {_ECHO.repr(value)}"
        super().__init__(f"{field}: {got}, expected {expected}")


#: rbh's own source files start with this (the directory of this package)
_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def _is_rbh(frame) -> bool:
    # by module as well as by file: a dataclass's generated __init__ has the file "<string>" but its
    # class's module's globals, and it stands between a user's FRFData(...) and __post_init__'s warning
    module = frame.f_globals.get("__name__", "")
    return (
        module == "rbh"
        or module.startswith("rbh.")
        or os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE_DIR)
    )


def user_stacklevel() -> int:
    """The ``stacklevel`` that makes :func:`warnings.warn` name the line that called into rbh.

    Call it as the argument of the warning, ``warnings.warn(text, DataWarning,
    stacklevel=user_stacklevel())``: the warning is then reported at the caller
    of rbh's outermost frame on the stack (the user's script, test or
    notebook cell), however deep inside rbh it was raised.  A fixed number
    cannot do that for code reached by several paths (a reader, a result's
    constructor), and Python 3.12's ``skip_file_prefixes`` stops at the first
    frame outside rbh, which is scipy's when an optimiser calls back into rbh.

    Returns
    -------
    int
        Frames from the function calling :func:`warnings.warn` (1) to the
        caller of the outermost rbh frame.
    """
    frame = sys._getframe(1)  # the function that passes this to warnings.warn: level 1
    level = outermost = 1
    while frame is not None:
        if _is_rbh(frame):
            outermost = level
        frame = frame.f_back
        level += 1
    return outermost + 1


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
