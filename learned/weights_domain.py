"""Which domain a model's label vocabulary belongs to, and the refusal of weights of another domain than the
one asked for (by the domain the file stores, else by that vocabulary), for learned.sampler's loading."""
from __future__ import annotations

import re
from pathlib import Path

from tamp.errors import UserError
from tamp.registry import get_domain, known_domains

__all__ = ["label_objects", "expresses", "vocabulary_domain", "check_weights", "first_line"]


def label_objects(label: str) -> list[str]:
    """The objects a label names: its arguments, as in 'pick(red):align', 'place(on=red):release',
    'investigate(barrel):drive'."""
    return re.findall(r"[(,=]([^(),=:]+)(?=[),])", label.partition(":")[0])


def expresses(domain: str, vocabulary: tuple[str, ...] | list[str]) -> bool:
    """Whether `vocabulary` is a label vocabulary of `domain`: the domain reads options from it,
    and the key label of every one of them is in it."""
    hooks = get_domain(domain).learned
    if hooks is None:
        return False
    if hooks.prompt is not None and tuple(vocabulary) == tuple(hooks.prompt.roles):
        return True  # a prompted model's object-free roles
    try:
        actions = list(hooks.actions(tuple(vocabulary)))
        return bool(actions) and all(hooks.key_label(a) in vocabulary for a in actions)
    except Exception:  # noqa: BLE001 - a vocabulary the domain cannot read at all
        return False


def vocabulary_domain(vocabulary: tuple[str, ...] | list[str], first: str | None = None) -> str | None:
    """The registered domain whose vocabulary this is (trying `first` first), or None."""
    names = ([first] if first else []) + [d for d in known_domains() if d != first]
    return next((d for d in names if expresses(d, vocabulary)), None)


def first_line(err: BaseException, limit: int = 160) -> str:
    """The first line of an error's text, without terminal colour codes, at most `limit` characters."""
    text = re.sub(r"\x1b\[[0-9;]*[A-Za-z]", "", str(err)).strip()
    return text.splitlines()[0][:limit].rstrip() if text else ""


def check_weights(path: Path, vocab: tuple[str, ...], stored: str | None, domain: str) -> None:
    """Refuse weights of another domain than `domain`: by the domain the file stores, else by its vocabulary."""
    if stored is not None and stored != domain:
        raise UserError(f"{path}: weights of the {stored!r} domain (as the file says), not of the {domain!r} "
                        f"domain; use that domain's weights")
    if not expresses(domain, vocab):
        other = vocabulary_domain(vocab)
        whose = f"of the {other!r} domain" if other else "of no known domain"
        raise UserError(f"{path}: weights {whose} (by their label vocabulary), not of the {domain!r} domain; "
                        "use that domain's weights")
