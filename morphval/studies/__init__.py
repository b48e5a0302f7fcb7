"""Closed-loop work: the thesis's scenarios with verdicts, growth studies and
controller morphing."""
