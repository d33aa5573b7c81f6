"""Reference implementations the fast code is tested against.

`bad_prefix` is the verifier's original bad-prefix search: a plain subset simulation of the
automaton restricted to states with a non-empty language, recomputed at every letter. The online
monitor (`ltlcraft.monitor`), which the verifier now uses, must agree with it on every word.
"""
from __future__ import annotations

from collections.abc import Sequence

from ltlcraft.logic.buchi import Buchi, letter_mask, nonempty_states


def bad_prefix(aut: Buchi, word: Sequence[str]) -> int | None:
    """The length of the shortest prefix of `word` after which no state of `aut` has a non-empty
    language (0: none at the start), or None when every prefix can still be continued."""
    live = nonempty_states(aut)
    current = {aut.initial} & live
    if not current:
        return 0
    for k, service in enumerate(word, 1):
        letter = letter_mask(aut, (service,))
        current = {e.dst for q in current for e in aut.edges[q] if e.dst in live and e.matches(letter)}
        if not current:
            return k
    return None
