"""Pure temporal logic: formulas, parsing, semantics, automata. Knows nothing of robots."""
