"""The instructor's side of the course: never shipped to students (not in the ``twolink`` wheel).

Keep this folder out of the repository students launch from (README, "Grading").
"""
