"""Replanning from a moving state when the cell changes (:func:`replan`): the rest of the motion
unchanged, a continuation joined at the state the arm is in, a certified stop, or an honest
"unavoidable"; for a motion of the tool point, of the whole arm, or a cycle's current leg."""

from optimization.replan.entry import replan
from optimization.replan.search import DEFAULT_COMMIT_S, Outcome, Replanned

__all__ = ["DEFAULT_COMMIT_S", "Outcome", "Replanned", "replan"]
