"""The language of what lelib says to a person: message catalogs (gettext) and the choice of language.

Every message a student or an instructor reads — the checker's feedback, reveals, hints,
widget labels, plot titles and axes, the command line's messages — is written in English in
the source as ``_("...")`` (``from lelib.i18n import gettext as _``; or ``ngettext(singular,
plural, n)``) and looked up at the moment
it is said in the catalog of the current language: ``lelib/locale/<lang>/LC_MESSAGES/lelib.mo``,
compiled from the ``.po`` beside it (GNU gettext through the standard library; Babel extracts
and compiles: ``make messages``).  English needs no catalog: a message without a translation
is said in English.

The language (:func:`language`), first that applies:

1. :func:`set_language` (``lelib.i18n.set_language('ru')``), for the whole process;
2. the environment variable ``LELIB_LANG`` (``ru``, ``en``; anything else is warned about once
   and English spoken);
3. the notebook's edition: a Russian-edition notebook lives under a directory ``ru`` (the
   course's ``course/ru/``) or in an assignment whose name ends in ``-ru`` — a kernel's
   working directory is its notebook's, and Jupyter tells a kernel its notebook's path
   (``JPY_SESSION_NAME``);
4. the user's locale (``LANGUAGE``, ``LC_ALL``, ``LC_MESSAGES``, ``LANG``: ``ru_RU.UTF-8``);
5. English.

Messages hold named ``{placeholders}`` filled with ``str.format`` after the lookup, so a
translation may reorder them; a test checks that every message has a Russian translation
with exactly the original's placeholders.

>>> with use("ru"):
...     _("{name} is right.").format(name="m311")
'm311 — верно.'
>>> with use("en"):
...     _("{name} is right.").format(name="m311")
'm311 is right.'
"""
from __future__ import annotations

import contextlib
import functools
import gettext as _gettext
import os
import re
import warnings

__all__ = ["LANGUAGES", "DOMAIN", "LOCALE_DIR", "language", "set_language", "use", "edition_of", "without_edition",
           "translation", "gettext", "ngettext", "N_", "unit"]

#: the languages lelib speaks (English is the source language)
LANGUAGES = ("en", "ru")
DOMAIN = "lelib"
LOCALE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "locale")

_chosen = None


def _code(value):
    """'ru' for 'ru', 'ru_RU.UTF-8', 'ru-RU' …; None for a language lelib does not speak."""
    if not value:
        return None
    code = re.split(r"[_.@-]", value.strip().lower(), maxsplit=1)[0]
    return code if code in LANGUAGES else None


def set_language(lang):
    """Speak ``lang`` (``'en'``, ``'ru'``) from now on in this process; ``None`` chooses again
    from the environment.  Returns the language now spoken."""
    global _chosen
    if lang is not None and _code(lang) is None:
        raise ValueError(f"language: expected one of {', '.join(LANGUAGES)}, got {lang!r}")
    _chosen = _code(lang) if lang is not None else None
    return language()


@contextlib.contextmanager
def use(lang):
    """Speak ``lang`` inside a ``with`` block (the grader uses it for a notebook's edition)."""
    global _chosen
    before = _chosen
    set_language(lang)
    try:
        yield language()
    finally:
        _chosen = before


def edition_of(path):
    """The language of the notebook edition a path belongs to (``course/ru/05-….ipynb`` → ``'ru'``,
    ``…/ps3-coefficients-ru/…`` → ``'ru'``), or None when it names none."""
    if not path:
        return None
    parts = [p for p in re.split(r"[\\/]+", str(path)) if p]
    for part in reversed(parts[-2:]):       # the notebook and its folder, not the whole path
        if part in LANGUAGES and part != "en":
            return part
        m = re.search(r"-([a-z]{2})$", os.path.splitext(part)[0] if part.endswith(".ipynb") else part)
        if m and m.group(1) in LANGUAGES and m.group(1) != "en":
            return m.group(1)
    return None


def without_edition(assignment):
    """The assignment an edition belongs to: ``'ps3-coefficients-ru'`` → ``'ps3-coefficients'``
    (a name without an edition's suffix is returned as it is).  Both editions of an assignment
    are one assignment for what does not depend on the language: a student's arm, its seed, the
    variant plan."""
    name = str(assignment)
    for lang in LANGUAGES:
        if lang != "en" and name.endswith(f"-{lang}") and len(name) > len(lang) + 1:
            return name[:-len(lang) - 1]
    return name


def language():
    """The language spoken now: ``'en'`` or ``'ru'`` (see the module's docstring for the order)."""
    if _chosen is not None:
        return _chosen
    env = os.environ.get("LELIB_LANG")
    if env:
        code = _code(env)
        if code is None:                # said once, then English: a typo must not break every check
            _warn_once(f"LELIB_LANG: expected one of {', '.join(LANGUAGES)}, got {env!r}; speaking English")
            return "en"
        return code
    for path in (os.environ.get("JPY_SESSION_NAME"), _cwd()):
        code = edition_of(path)
        if code:
            return code
    for var in ("LANGUAGE", "LC_ALL", "LC_MESSAGES", "LANG"):
        value = os.environ.get(var)
        if value:                       # the first one set decides, as in gettext
            return _code(value.split(":")[0]) or "en"
    return "en"


@functools.lru_cache(maxsize=None)
def _warn_once(text):
    warnings.warn(text, stacklevel=3)


def _cwd():
    try:
        return os.getcwd()
    except OSError:                     # a deleted working directory
        return None


@functools.lru_cache(maxsize=None)
def translation(lang):
    """The gettext translations of ``lang`` (English: the messages themselves)."""
    if lang == "en":
        return _gettext.NullTranslations()
    return _gettext.translation(DOMAIN, LOCALE_DIR, languages=[lang])


def gettext(message):
    """``message`` in the current language (a message without a translation stays English).

    Modules import it as ``_`` (``from lelib.i18n import gettext as _``): the name Babel and
    gettext look for."""
    return translation(language()).gettext(message)


_ = gettext


def ngettext(singular, plural, n):
    """The form of a message for the count ``n`` in the current language (Russian has three)."""
    return translation(language()).ngettext(singular, plural, n)


def N_(message):
    """Mark a message to translate where it is written (a table, a constant) and return it
    unchanged: it is translated where it is said, with :func:`_`."""
    return message


#: SI unit symbols in Russian (ГОСТ 8.417): kg·m² → кг·м²
_UNITS_RU = {"kg": "кг", "m": "м", "N": "Н", "s": "с", "rad": "рад"}
_UNIT_WORD = re.compile(r"(?<![A-Za-z])(kg|rad|m|N|s)(?![A-Za-z])")


def unit(text):
    """A unit (``'kg·m²'``, ``'N·m'``, ``'rad'``) written as the current language writes it."""
    if language() != "ru" or not text:
        return text
    return _UNIT_WORD.sub(lambda m: _UNITS_RU[m.group(1)], text)
