"""Replanning from a moving state when the cell changes (:func:`replan`): the rest of the motion
unchanged, a continuation joined at the state the arm is in, a certified stop, or an honest
"unavoidable"; for a motion of the tool point, of the whole arm, or a cycle's current leg.
:class:`Replanner` keeps a motion under way read and answers at once when a change leaves it
alone."""

from optimization.replan.entry import replan
from optimization.replan.search import DEFAULT_COMMIT_S, Outcome, Replanned
from optimization.replan.warm import Replanner

__all__ = ["DEFAULT_COMMIT_S", "Outcome", "Replanned", "Replanner", "replan"]
