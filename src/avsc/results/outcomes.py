"""The outcomes of one run as the envelope study classifies them (:mod:`avsc.studies.envelope`).

Kept here, with the other things measured from a run, so that the study that classifies runs
and the view that draws the map (:mod:`avsc.views.envelope_plot`) share them without the view
importing the study.
"""

OUTCOMES = ("avoided", "collided", "lost tracking", "diverged")
"""Every outcome, in the order of the envelope map's colour scale."""
