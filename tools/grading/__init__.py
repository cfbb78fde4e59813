"""The grading engine behind ``make grade`` (``tools/grade.py``): see that script's docstring."""
