"""Replanning from a moving state when the cell changes (:func:`replan`): the rest of the motion
unchanged, a continuation joined at the state the arm is in, a certified stop, or an honest
"unavoidable"."""

from optimization.replan.search import DEFAULT_COMMIT_S, Outcome, Replanned, replan

__all__ = ["DEFAULT_COMMIT_S", "Outcome", "Replanned", "replan"]
